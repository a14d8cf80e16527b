"""Pure numeric core: numpy arrays and small frozen dataclasses in, the same out.

Never imports click, never reads or writes files, never prints.
"""
