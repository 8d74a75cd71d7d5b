"""The proposal of a job (SPEC §17, §21): priced as the job, from a base or not, with each block's accuracy, and
its figures those `planner-gui evaluate --json` gives the job (issue found trying the app: a job without a base
had been priced as one block, and page 1 stated one scenario's accuracy on an unlocated block)."""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
import subprocess

import pytest

from planner_gui.cli import main
from planner_gui.export.pdf import export_proposal
from planner_gui.project import fileformat
from planner_gui.resources import example_project_path

JOB = example_project_path().parent / "job-two-blocks.json"
RESOLUTION = 16


def pdf_text(path) -> str:
    if shutil.which("pdftotext") is None:
        pytest.skip("pdftotext is not on PATH")
    text = subprocess.run(["pdftotext", "-layout", str(path), "-"], capture_output=True, text=True, check=True).stdout
    return " ".join(text.split())


def evaluated(project_path, capsys) -> dict:
    capsys.readouterr()
    assert main(["evaluate", str(project_path), "--json", "--resolution", str(RESOLUTION)]) == 0
    return json.loads(capsys.readouterr().out)["job"]


def share_words(share: float) -> str:
    """As the proposal prints a share: rounded down to 0.1 %."""
    return f"{math.floor(share * 1000 + 1e-9) / 10:.1f} %"


@pytest.mark.parametrize("base", [True, False])
def test_a_job_is_priced_and_judged_block_by_block_as_evaluate_says(tmp_path, capsys, base):
    project = fileformat.load(JOB)
    if not base:
        project.job = dataclasses.replace(project.job, base=None)
    path = tmp_path / "job.json"
    fileformat.save(project, path)
    job = evaluated(path, capsys)
    export_proposal(fileformat.load(path), tmp_path / "job.pdf", resolution=RESOLUTION)
    text = pdf_text(tmp_path / "job.pdf")
    assert f"Grand total ({project.bid.currency}) {job['bid']['client']['grand_total']:,.2f}" in text
    assert "the job's 2 blocks, each its own scenario" in text and "Accuracy of each block" in text
    assert "Accuracy of the offered option" not in text.split("The job:")[0]  # not on page 1 for a job
    for block, figures in zip(project.job.blocks, job["blocks"]):
        assert block.name in text
        assert share_words(figures["share_within_requirement"]) in text, block.name
    assert ("flown from YBAS Alice Springs" in text) == base and ("No base airport" in text) == (not base)
    assert "Grand total: each option's own price with tax on the project's block alone" in text


def test_a_blocks_dem_judges_its_statement_and_no_page_describes_an_option_not_flown(tmp_path, capsys):
    # The Jacksboro block as a job's only block, with its DEM: page 1 and the job page state the figures over
    # the DEM as `evaluate --json` gives them (not the flat ones), and no page describes the offered option.
    import shutil

    from planner_gui.resources import resources_dir

    examples = resources_dir() / "examples"
    shutil.copytree(examples / "terrain", tmp_path / "terrain")
    data = json.loads((examples / "terrain-jacksboro.json").read_text())
    block = data["project"]["block"]
    flown = data["scenarios"][0]["name"]
    data["version"] = 3
    data["project"]["job"] = {"blocks": [{"name": "Jacksboro", "scenario": flown, "polygon": block["polygon"],
                                          "heading_deg": block.get("heading_deg", 0),
                                          "terrain": {"path": "terrain/jacksboro.asc"}}]}
    path = tmp_path / "job-dem.json"
    path.write_text(json.dumps(data))
    job = evaluated(path, capsys)
    terrain = job["blocks"][0]["terrain"]
    assert terrain is not None
    capsys.readouterr()
    assert main(["export", str(path), "-o", str(tmp_path / "job.pdf"), "--resolution", str(RESOLUTION)]) == 0
    text = pdf_text(tmp_path / "job.pdf")
    page1 = text.split("The job:")[0]
    assert "the job's block, flying its own scenario" in page1
    assert f"its DEM {terrain['rmse_z_m']:.1f}" in page1
    assert share_words(terrain["share_within_requirement"]) in page1
    assert "The offered option:" not in text and "Accuracy over the terrain:" not in text
