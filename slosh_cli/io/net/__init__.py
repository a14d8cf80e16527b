"""Network I/O: the EGM (Externally Guided Motion) link to an ABB IRC5 and a simulated IRC5.

The messages are ABB's ``egm.proto`` as generated and shipped in ``abb_robot_client``; the
session's rules are pure (``slosh_cli.core.execute``), these modules only move datagrams.
"""
