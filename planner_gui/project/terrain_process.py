"""Terrain evaluations in a process of their own (issue 24, item 16).

A DEM evaluation runs Python for a tenth of a second to several seconds.  In a thread of the window's
process it shares the interpreter's lock with the UI thread, and the window's pauses over a DEM doubled
(Jacksboro on a loaded machine: 45 ms a pause, the median of the edits', with the evaluations in threads;
20 ms with them gone).  A
`TerrainLane` hands each evaluation to a child process that keeps running between them (started on the
first, in about half a second; its DEM read cached as the window's is) and waits for the answer in the
calling thread, which holds the lock only to relay the progress and to unpickle the result.

A lane evaluates one scenario at a time.  The window's table figures and its Terrain map share one (`lane`),
so that the DEM is read once, into one child; a map's row cancels the figures' evaluation of another row,
which is done again after it (`TerrainFigureCache`).
"""

from __future__ import annotations

import multiprocessing
import pickle
import threading
from multiprocessing.connection import Connection
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from ..core.plan_error import PlanError
from ..terrain.evaluate import Cancelled, Progress, TerrainCancelled, TerrainResult
from .project import Project

if TYPE_CHECKING:
    from .terrain import Answer

POLL_S = 0.05
"""How often a waiting caller looks at its cancel flag."""
PROGRESS_STEP = 0.01
"""The child reports progress in steps of at least this share."""


class TerrainProcessFailed(RuntimeError):
    """The child process stopped (killed, out of memory) before it answered; the next call starts another."""


class TerrainProcessUnavailable(TerrainProcessFailed):
    """No child process could be started (the system refused one): the caller may evaluate itself."""


class TerrainLane:
    """One child process evaluating scenarios over their DEM, one at a time (callers queue on a lock)."""

    def __init__(self, name: str, target: Callable[[Connection, Any], None] | None = None) -> None:
        self.name = name
        self._target = serve if target is None else target
        """What the child runs (`serve`; tests wrap it)."""
        self._lock = threading.Lock()
        self._process: Any = None
        self._connection: Connection | None = None
        self._cancel: Any = None
        self._closed = False
        """`close` was called: no more evaluations (the app is quitting)."""

    def evaluate(self, path: str | Path, project: Project, progress: Progress | None = None,
                 cancelled: Cancelled | None = None, answer: Answer = "result") -> Any:
        """`terrain.source.terrain_result` of ``project``'s one scenario over the DEM at ``path`` (read as
        `project.terrain.shared_scenario_dem` reads it), in the child, as ``answer`` asks
        (`project.terrain.terrain_answer`: the whole result, its figures or the terrain map's picture).
        Raises what it raises (`PlanError`, `TerrainCancelled` once ``cancelled()`` says so), or
        `TerrainProcessFailed`.

        After a figures-only answer the child keeps the result: the map asking for the row the figures'
        worker has just done is answered without evaluating it again."""
        while not self._lock.acquire(timeout=POLL_S):
            if self._closed or (cancelled is not None and cancelled()):
                raise TerrainCancelled()
        answered = False
        try:
            if self._closed:
                raise TerrainCancelled()
            connection = self._started()
            self._cancel.clear()
            connection.send((str(path), project, answer))
            while True:
                if self._closed or (cancelled is not None and cancelled()):
                    self._cancel.set()  # the child stops at its next progress step and answers "cancelled"
                if not connection.poll(POLL_S):
                    if not self._process.is_alive():
                        raise self._failed()
                    continue
                try:
                    kind, value = connection.recv()
                except (EOFError, OSError):
                    raise self._failed() from None
                if kind == "progress":
                    if progress is not None:
                        progress(value)
                    continue
                answered = True
                if kind == "result":
                    return value
                if kind == "refused":
                    raise PlanError(*value)
                if kind == "cancelled":
                    raise TerrainCancelled()
                raise RuntimeError(value)  # "failed": the child's exception, named
        finally:
            if not answered:  # left mid-way (a callback raised, the child died): its answer must not reach
                self._stop()  # the next caller, so the child goes with it
            self._lock.release()

    def close(self) -> None:
        """Stop the child for good: an evaluation under way is cancelled (raises `TerrainCancelled`), and so
        is every later one."""
        self._closed = True
        if self._cancel is not None:
            self._cancel.set()
        acquired = self._lock.acquire(timeout=2.0)  # the caller's evaluation stops at its next progress step
        try:
            self._stop()
        finally:
            if acquired:
                self._lock.release()

    @property
    def running(self) -> bool:
        return self._process is not None and self._process.is_alive()

    def _started(self) -> Connection:
        if self._process is not None and self._process.is_alive() and self._connection is not None:
            return self._connection
        self._stop()
        context = multiprocessing.get_context("spawn")  # never fork a process running Qt and threads
        ends: list[Connection] = []
        try:
            ours, theirs = context.Pipe()
            ends = [ours, theirs]
            self._cancel = context.Event()  # the first also starts multiprocessing's resource tracker
            process = context.Process(target=self._target, args=(theirs, self._cancel),
                                      name=f"planner-{self.name}", daemon=True)
            process.start()
        except Exception as error:  # noqa: BLE001 - refused by the system: the caller evaluates itself
            for end in ends:
                end.close()
            raise TerrainProcessUnavailable(f"cannot start the terrain evaluation's process: {error}") from None
        self._process = process
        theirs.close()
        self._connection = ours
        return ours

    def _failed(self) -> TerrainProcessFailed:
        code = self._process.exitcode if self._process is not None else None
        self._stop()
        return TerrainProcessFailed(f"the terrain evaluation's process stopped (exit code {code}); "
                                    "it is started again for the next scenario")

    def _stop(self) -> None:
        if self._connection is not None:
            self._connection.close()  # the child's recv ends: it returns
            self._connection = None
        if self._process is not None:
            self._process.join(1.0)
            if self._process.is_alive():
                self._process.terminate()
                self._process.join(1.0)
            if self._process.is_alive():
                self._process.kill()
                self._process.join(1.0)
            self._process = None


def serve(connection: Connection, cancel: Any) -> None:
    """The child: evaluate each request ``(path, project, answer)`` received, answer ``(kind, value)``, until
    the parent closes its end."""
    from .terrain import evaluate_alone, result_key, terrain_answer

    last: tuple[tuple, TerrainResult] | None = None
    """The last result whose figures alone were asked for: the map may ask for its picture next."""
    while True:
        try:
            path, project, asked = connection.recv()
        except (EOFError, OSError):
            return
        key = result_key(Path(path), project.scenarios[0], project.block, project.bid.run_in_m)
        reported = [-1.0]

        def progress(fraction: float) -> None:
            if fraction >= 1.0 or fraction - reported[0] >= PROGRESS_STEP:
                reported[0] = fraction
                connection.send(("progress", fraction))

        try:
            if last is not None and last[0] == key:
                result = last[1]
            else:
                last = None  # the last result's memory goes before the next is made
                result = evaluate_alone(Path(path), project, progress, cancel.is_set)
            # Kept only after a figures-only answer: after the picture or the whole result, nobody asks again
            # (a DEM held whole gives results of 100 MB).
            last = (key, result) if asked == "figures" else None
            answer: tuple[str, Any] = ("result", terrain_answer(result, project, asked))
            del result
        except TerrainCancelled:
            answer = ("cancelled", None)
        except PlanError as error:
            answer = ("refused", (error.field, _picklable(error.value), error.rule))
        except Exception as error:  # noqa: BLE001 - the parent shows it; never lost in the child
            answer = ("failed", f"{type(error).__name__}: {error}")
        try:
            connection.send(answer)
        except (OSError, EOFError):
            return  # the parent has gone
        except Exception as error:  # noqa: BLE001 - an answer that does not pickle: say so instead
            connection.send(("failed", f"{type(error).__name__}: {error}"))


def _picklable(value: Any) -> Any:
    """``value`` if it crosses to the parent, else its words (a refusal names the value it was given)."""
    try:
        pickle.dumps(value)
    except Exception:  # noqa: BLE001 - whatever pickle refuses
        return repr(value)
    return value


_LANES: dict[str, TerrainLane] = {}
_LANES_LOCK = threading.Lock()


def lane(name: str = "terrain") -> TerrainLane:
    """The app's lane ``name``: one child process, shared by its windows."""
    with _LANES_LOCK:
        if name not in _LANES:
            _LANES[name] = TerrainLane(name)
        return _LANES[name]


def close_lanes() -> None:
    """Stop every lane's child (the app is quitting; tests); a later `lane` starts a new one."""
    with _LANES_LOCK:
        lanes = list(_LANES.values())
        _LANES.clear()
    for each in lanes:
        each.close()
