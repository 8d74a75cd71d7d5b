"""Entry point of the console program ``planner-gui-cli``: the whole command line.

``planner-gui-cli evaluate|export|reproduce ...`` print to the terminal; with no command it opens the app,
as ``planner-gui`` does.
"""

import multiprocessing
import sys

from planner_gui.launcher import main

if __name__ == "__main__":
    multiprocessing.freeze_support()  # a frozen child process must not rerun the command line
    sys.exit(main())
