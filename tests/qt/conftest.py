"""Qt tests: skipped where PySide6 is not installed."""

import pytest

pytest.importorskip("PySide6")
