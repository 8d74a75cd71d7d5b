"""The desktop app (PySide6 + pyqtgraph).  The only package that imports Qt."""

import os

os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")

import PySide6  # noqa: E402,F401  (pyqtgraph must find PySide6 first)
