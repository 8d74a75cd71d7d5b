#!/usr/bin/env bash
# Build the offline field-office bundle dist/planner-gui/ (planner-gui + planner-gui-cli, one folder).
#
#     bash packaging/build.sh            (from any directory; run it again to rebuild)
#
# It builds in its own venv, build/venv-bundle, holding only packaging/requirements-bundle.txt (the runtime
# dependencies and PyInstaller: no dev or test tools, PySide6-Essentials only). The venv is made again
# when that file or the Python changes. PYTHON=/path/to/python3 picks the interpreter the bundle ships.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PYTHON="${PYTHON:-python3}"
VENV="$ROOT/build/venv-bundle"
REQUIREMENTS="$ROOT/packaging/requirements-bundle.txt"
DIST="$ROOT/dist"
WORK="$ROOT/build/pyinstaller"
LOG="$ROOT/build/build-bundle.log"

# Nothing from the caller's Python setup leaks into the build.
unset PYTHONPATH PYTHONHOME VIRTUAL_ENV PYTHONSTARTUP
export PYTHONNOUSERSITE=1 PIP_DISABLE_PIP_VERSION_CHECK=1

started=$(date +%s)
mkdir -p "$ROOT/build"
: >"$LOG"

fail() {
    echo "build.sh: $*" >&2
    echo "build.sh: last lines of $LOG:" >&2
    tail -n 30 "$LOG" >&2
    exit 1
}

# The venv is reused while its stamp (requirements + interpreter) still matches.
stamp="$( (cat "$REQUIREMENTS"; "$PYTHON" -c 'import sys; print(sys.version, sys.executable)') | sha256sum | cut -d' ' -f1)"
if [[ ! -x "$VENV/bin/python" || "$(cat "$VENV/.stamp" 2>/dev/null || true)" != "$stamp" ]]; then
    echo "== bundle venv: $VENV (from $("$PYTHON" -c 'import sys; print(sys.executable)'))"
    rm -rf "$VENV"
    "$PYTHON" -m venv "$VENV" >>"$LOG" 2>&1 || fail "cannot create the venv with $PYTHON -m venv"
    "$VENV/bin/python" -m pip install -q -r "$REQUIREMENTS" >>"$LOG" 2>&1 \
        || fail "pip install -r packaging/requirements-bundle.txt failed"
    echo "$stamp" >"$VENV/.stamp"
else
    echo "== bundle venv: $VENV (reused)"
fi

# PyInstaller aborts with several Qt bindings; make sure of what is in the venv before a long build.
"$VENV/bin/python" -I - >>"$LOG" 2>&1 <<'EOF' || fail "the bundle venv is not clean (see above)"
import importlib.util, sys
extra = [m for m in ("PyQt5", "PyQt6", "PySide2", "pytest", "hypothesis")
         if importlib.util.find_spec(m) is not None]
from importlib.metadata import distributions
full_pyside = [d.metadata["Name"] for d in distributions() if d.metadata["Name"] in ("PySide6", "PySide6_Addons", "PySide6-Addons")]
if extra or full_pyside:
    sys.exit(f"unexpected in the bundle venv: {extra + full_pyside}")
EOF

echo "== pyinstaller packaging/planner_gui.spec"
# From the repository root so that the project is imported from its source (pathex in the spec).
(cd "$ROOT" && "$VENV/bin/python" -m PyInstaller --noconfirm --log-level WARN \
    --distpath "$DIST" --workpath "$WORK" packaging/planner_gui.spec) >>"$LOG" 2>&1 \
    || fail "PyInstaller failed"

BUNDLE="$DIST/planner-gui"
for program in planner-gui planner-gui-cli; do
    [[ -x "$BUNDLE/$program" || -f "$BUNDLE/$program.exe" ]] || fail "no $program in $BUNDLE"
done

seconds=$(( $(date +%s) - started ))
size="$(du -sh "$BUNDLE" | cut -f1)"
echo "== built $BUNDLE: $size in ${seconds} s"
echo "   warnings: $WORK/planner_gui/warn-planner_gui.txt; log: $LOG"
