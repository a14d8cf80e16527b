"""Imported first by the frame pool's forkserver (io/frame_fit.py), and only there.

The pool's processes say nothing on the terminal: their results and errors travel back to the
parent, which reports them in its one line. Their stdout and stderr go to /dev/null (nor do
they hold the parent's pipes open after it has exited), so that neither
library chatter (OpenCV, Open3D) nor the traceback of a worker started while the parent is
already exiting (Ctrl-C during start-up) reaches the user. ``slosh --debug`` keeps it
(``SLOSH_DEBUG`` in the environment).
"""

import os

if not os.environ.get("SLOSH_DEBUG"):
    _null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(_null, 1)
    os.dup2(_null, 2)
    os.close(_null)
