"""``python -m planner_gui``: the same program as ``planner-gui``."""

import sys

from .launcher import main

if __name__ == "__main__":
    sys.exit(main())
