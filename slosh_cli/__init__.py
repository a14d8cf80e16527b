"""slosh: carry open containers of liquid fast without spilling.

Three jobs after Maderna et al., ICRA 2018: identify the liquid's sloshing model from a depth
recording, plan a reactive anti-spilling joint trajectory, and verify (certify) the maximum
sloshing angle of any trajectory.

Layers (the folders show them):

* :mod:`slosh_cli.core`  -- pure numerics: arrays and frozen dataclasses in and out, no I/O;
* :mod:`slosh_cli.io`    -- every file format, files <-> core objects, errors with file/line;
* :mod:`slosh_cli.plots` -- PNG figures of core results;
* :mod:`slosh_cli.cli`   -- thin click commands; the only place that sets exit codes.

Importing this package is cheap: it pulls in none of the heavy libraries.
"""

__version__ = "0.1.0"
