"""Cancelling an export: the caller's flag, looked at between the export's steps (no Qt)."""

from __future__ import annotations

from typing import Callable

Cancelled = Callable[[], bool]


class ExportCancelled(Exception):
    """The caller's cancel flag was raised: the export stopped before the file was replaced."""


def stop_if_cancelled(cancelled: Cancelled | None) -> None:
    """Raise `ExportCancelled` when ``cancelled()`` is True (nothing when no flag was given)."""
    if cancelled is not None and cancelled():
        raise ExportCancelled()
