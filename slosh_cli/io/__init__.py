"""File formats: every file slosh reads or writes, converted to and from core objects.

Every failure is an :class:`slosh_cli.errors.InputError` naming the file, line and field.
"""
