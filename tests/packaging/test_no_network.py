"""The program opens no network connection: field offices have none, and nothing may be fetched at run time.

Each command runs in a child process with a guard installed before the program starts. The guard replaces
``socket.socket.connect``/``connect_ex``/``sendto``, ``socket.create_connection``, ``socket.getaddrinfo``
and ``gethostbyname``, and adds an audit hook for the same calls made any other way from Python; each call
is written to a log and raises. A second check runs the same commands under ``strace`` (when it is
installed) and looks for ``connect``/``sendto`` system calls to an IPv4 or IPv6 address, which also catches
a connection made by C++ (Qt) below Python. Both checks are first shown to catch a deliberate connection.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from planner_gui.resources import example_project_path

TIMEOUT_S = 240

# Runs in the child before the program. Local (AF_UNIX) sockets are allowed: they are not a network.
GUARD = textwrap.dedent("""
    import atexit, json, os, socket, sys

    _LOG = os.environ["NO_NETWORK_LOG"]

    def _record(call, detail):
        with open(_LOG, "a", encoding="utf-8") as log:
            log.write(json.dumps({"call": call, "detail": repr(detail)}) + "\\n")
        raise OSError("blocked by the no-network guard: " + call + " " + repr(detail))

    def _is_local(sock):
        return getattr(socket, "AF_UNIX", None) is not None and sock.family == socket.AF_UNIX

    _connect, _connect_ex, _sendto = socket.socket.connect, socket.socket.connect_ex, socket.socket.sendto

    def connect(self, address):
        if not _is_local(self):
            _record("socket.connect", address)
        return _connect(self, address)

    def connect_ex(self, address):
        if not _is_local(self):
            _record("socket.connect_ex", address)
        return _connect_ex(self, address)

    def sendto(self, data, *args):
        if not _is_local(self):
            _record("socket.sendto", args[-1])
        return _sendto(self, data, *args)

    socket.socket.connect, socket.socket.connect_ex, socket.socket.sendto = connect, connect_ex, sendto
    socket.create_connection = lambda address, *a, **k: _record("socket.create_connection", address)
    socket.getaddrinfo = lambda host, *a, **k: _record("socket.getaddrinfo", host)
    socket.gethostbyname = lambda host: _record("socket.gethostbyname", host)
    socket.gethostbyname_ex = lambda host: _record("socket.gethostbyname_ex", host)

    # The same calls made on _socket directly (or by a library holding the originals) raise audit events.
    _EVENTS = {"socket.connect", "socket.sendto", "socket.sendmsg", "socket.getaddrinfo",
               "socket.gethostbyname", "socket.gethostbyaddr"}

    def _audit(event, args):
        if event in _EVENTS:
            if event in ("socket.connect", "socket.sendto", "socket.sendmsg") and _is_local(args[0]):
                return
            _record(event, args[1:])

    sys.addaudithook(_audit)

    @atexit.register
    def _loaded():
        maps = ""
        try:
            with open("/proc/self/maps", encoding="utf-8", errors="replace") as f:
                maps = f.read()
        except OSError:
            pass
        with open(_LOG, "a", encoding="utf-8") as log:
            log.write(json.dumps({"call": "exit",
                                  "qt_network_module": "PySide6.QtNetwork" in sys.modules,
                                  "qt_network_library": "libQt6Network" in maps}) + "\\n")
""")

RUN_PROGRAM = "import sys; from planner_gui.launcher import main; sys.exit(main(sys.argv[1:]))"


def run_guarded(tmp_path: Path, code: str, *args: str) -> tuple[subprocess.CompletedProcess, list[dict]]:
    """Run ``code`` after the guard in a child Python; returns the result and the guard's log."""
    log = tmp_path / "network.log"
    log.unlink(missing_ok=True)
    env = {**os.environ, "NO_NETWORK_LOG": str(log), "QT_QPA_PLATFORM": "offscreen"}
    result = subprocess.run([sys.executable, "-c", GUARD + code, *args], capture_output=True, text=True,
                            timeout=TIMEOUT_S, env=env, cwd=tmp_path)
    entries = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()] if log.exists() else []
    return result, entries


def network_calls(entries: list[dict]) -> list[dict]:
    return [entry for entry in entries if entry["call"] != "exit"]


def assert_no_network(result: subprocess.CompletedProcess, entries: list[dict]) -> None:
    assert result.returncode == 0, result.stderr
    assert network_calls(entries) == []
    exits = [entry for entry in entries if entry["call"] == "exit"]
    assert len(exits) == 1, "the guard did not run to the end of the program"
    assert not exits[0]["qt_network_module"], "PySide6.QtNetwork was imported"
    assert not exits[0]["qt_network_library"], "libQt6Network was loaded"


def has_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ImportError:
        return False


needs_export = pytest.mark.skipif(not has_module("planner_gui.export.excel"),
                                  reason="planner_gui.export.excel is not there yet")
needs_app = pytest.mark.skipif(not (has_module("PySide6") and has_module("planner_gui.qt.app")),
                               reason="PySide6 or planner_gui.qt.app is missing")


# The guard itself: a test that could not fail would prove nothing.
DELIBERATE_CONNECTIONS = textwrap.dedent("""
    import _socket, socket, urllib.request
    attempts = [
        lambda: socket.create_connection(("192.0.2.1", 80), timeout=1),
        lambda: socket.socket(socket.AF_INET, socket.SOCK_STREAM).connect(("127.0.0.1", 9)),
        lambda: socket.socket(socket.AF_INET6, socket.SOCK_STREAM).connect_ex(("::1", 9)),
        lambda: socket.socket(socket.AF_INET, socket.SOCK_DGRAM).sendto(b"x", ("127.0.0.1", 9)),
        lambda: _socket.socket(_socket.AF_INET, _socket.SOCK_STREAM).connect(("127.0.0.1", 9)),
        lambda: _socket.getaddrinfo("example.invalid", 80),
        lambda: urllib.request.urlopen("http://example.invalid/", timeout=1),
    ]
    blocked = 0
    for attempt in attempts:
        try:
            attempt()
        except OSError as error:
            blocked += "no-network guard" in str(error) or "no-network guard" in str(getattr(error, "reason", ""))
    print(blocked, len(attempts))
""")


def test_the_guard_catches_deliberate_connections(tmp_path):
    result, entries = run_guarded(tmp_path, DELIBERATE_CONNECTIONS)
    assert result.returncode == 0, result.stderr
    blocked, attempted = map(int, result.stdout.split())
    assert blocked == attempted == 7
    calls = {entry["call"] for entry in network_calls(entries)}
    assert {"socket.create_connection", "socket.connect", "socket.connect_ex", "socket.sendto",
            "socket.getaddrinfo"} <= calls


def test_the_guard_lets_local_sockets_through(tmp_path):
    code = "import socket; a, b = socket.socketpair(); a.sendall(b'ok'); print(b.recv(2).decode())"
    result, entries = run_guarded(tmp_path, code)
    assert result.stdout.strip() == "ok", result.stderr
    assert network_calls(entries) == []


def test_evaluate_opens_no_connection(tmp_path):
    result, entries = run_guarded(tmp_path, RUN_PROGRAM, "evaluate", str(example_project_path()), "--json")
    assert_no_network(result, entries)
    assert len(json.loads(result.stdout)["scenarios"]) == 29


def test_reproduce_opens_no_connection(tmp_path):
    result, entries = run_guarded(tmp_path, RUN_PROGRAM, "reproduce")
    assert_no_network(result, entries)


@needs_export
def test_export_opens_no_connection(tmp_path):
    workbook = tmp_path / "bid.xlsx"
    result, entries = run_guarded(tmp_path, RUN_PROGRAM, "export", str(example_project_path()), "-o", str(workbook))
    assert_no_network(result, entries)
    assert workbook.stat().st_size > 0


@pytest.mark.qt
@needs_app
def test_starting_the_window_opens_no_connection(tmp_path):
    png = tmp_path / "window.png"
    result, entries = run_guarded(tmp_path, RUN_PROGRAM, "--screenshot", str(png))
    assert_no_network(result, entries)
    assert png.stat().st_size > 1000


# The same below Python: the system calls of the whole process tree.
STRACE = shutil.which("strace")
INET_CALL = re.compile(r"\b(connect|sendto|sendmsg)\(\d+, .*sa_family=AF_INET6?\b")


def run_traced(tmp_path: Path, code: str, *args: str) -> tuple[subprocess.CompletedProcess, list[str]]:
    trace = tmp_path / "strace.log"
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    command = [STRACE, "-f", "-qq", "-e", "signal=none", "-e", "trace=connect,sendto,sendmsg",
               "-o", str(trace), sys.executable, "-c", code, *args]
    result = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT_S, env=env, cwd=tmp_path)
    lines = trace.read_text(encoding="utf-8", errors="replace").splitlines() if trace.exists() else []
    return result, [line for line in lines if INET_CALL.search(line)]


def strace_works() -> bool:
    if STRACE is None:
        return False
    probe = subprocess.run([STRACE, "-qq", "-o", os.devnull, "true"], capture_output=True, timeout=30)
    return probe.returncode == 0  # ptrace can be forbidden in a container


needs_strace = pytest.mark.skipif(not strace_works(), reason="strace is not installed or cannot trace here")


@needs_strace
def test_strace_sees_a_deliberate_connection(tmp_path):
    code = ("import socket; s = socket.socket(); s.settimeout(1)\n"
            "try: s.connect(('127.0.0.1', 9))\nexcept OSError: pass")
    result, inet_calls = run_traced(tmp_path, code)
    assert result.returncode == 0, result.stderr
    assert len(inet_calls) == 1 and "127.0.0.1" in inet_calls[0]


TRACED_COMMANDS = [
    pytest.param(["evaluate", str(example_project_path()), "--json"], id="evaluate"),
    pytest.param(["export", str(example_project_path()), "-o", "bid.xlsx"], id="export", marks=needs_export),
    pytest.param(["--screenshot", "window.png"], id="window", marks=[needs_app, pytest.mark.qt]),
]


@needs_strace
@pytest.mark.parametrize("args", TRACED_COMMANDS)
def test_no_connect_system_call(tmp_path, args):
    result, inet_calls = run_traced(tmp_path, RUN_PROGRAM, *args)
    assert result.returncode == 0, result.stderr
    assert inet_calls == []
