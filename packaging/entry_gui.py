"""Entry point of the windowed program ``planner-gui``: opens the desktop app.

On Windows and macOS a windowed program has no console: ``sys.stdout`` and ``sys.stderr`` are ``None``, and
the first ``print`` (argparse's usage message, a one-line error) would raise. Those go nowhere instead;
the console program ``planner-gui-cli`` is the one to use for the commands.
"""

import multiprocessing
import os
import sys

if sys.stdout is None:
    sys.stdout = open(os.devnull, "w", encoding="utf-8")
if sys.stderr is None:
    sys.stderr = open(os.devnull, "w", encoding="utf-8")

from planner_gui.launcher import main  # noqa: E402

if __name__ == "__main__":
    multiprocessing.freeze_support()
    sys.exit(main())
