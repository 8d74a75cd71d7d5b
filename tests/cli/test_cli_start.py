"""The command line imports only what a command uses (issue 24, item 14): a one-scenario ``evaluate`` of a
project without a located block loads none of pyproj, rasterio, shapely (nor the exports' libraries or Qt);
a located project still loads them, and its figures over the block come out."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from planner_gui.resources import example_project_path, resources_dir

HEAVY = ("pyproj", "rasterio", "shapely", "affine", "openpyxl", "reportlab", "PySide6", "pyqtgraph")

RUN = textwrap.dedent("""
    import json, sys
    from planner_gui.cli import main
    code = main(sys.argv[1:])
    print(json.dumps({"code": code, "loaded": sorted({m.split(".")[0] for m in sys.modules}
                                                     & set(%r))}), file=sys.stderr)
""" % (HEAVY,))


def run_main(*args: str) -> tuple[dict, str]:
    done = subprocess.run([sys.executable, "-c", RUN, *args], capture_output=True, text=True, timeout=300)
    report = json.loads(done.stderr.strip().splitlines()[-1])
    return report, done.stdout


@pytest.fixture
def one_scenario(tmp_path: Path) -> Path:
    example = json.loads(example_project_path().read_text(encoding="utf-8"))
    assert "block" not in example["project"]  # the bundled example is not located
    example["scenarios"] = example["scenarios"][:1]
    path = tmp_path / "one.json"
    path.write_text(json.dumps(example), encoding="utf-8")
    return path


@pytest.mark.parametrize("as_json", [False, True])
def test_evaluate_of_a_plain_project_imports_no_geo_library(one_scenario: Path, as_json: bool) -> None:
    report, out = run_main("evaluate", str(one_scenario), *(["--json"] if as_json else []))
    assert report == {"code": 0, "loaded": []}
    name = json.loads(one_scenario.read_text(encoding="utf-8"))["scenarios"][0]["name"]
    assert name in out  # the command did its work


def test_evaluate_of_a_located_project_still_loads_them(tmp_path: Path) -> None:
    source = resources_dir() / "examples" / "terrain-jacksboro.json"
    report, out = run_main("evaluate", str(source), "--json", "--resolution", "16")
    assert report["code"] == 0 and {"pyproj", "shapely"} <= set(report["loaded"])
    assert json.loads(out)["scenarios"]
