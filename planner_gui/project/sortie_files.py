"""The job's sorties and bid for the command line and the app: ``sorties --json``, ``evaluate --json``'s
``job`` and the sorties' files, written atomically."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..core.plan_error import PlanError
from ..core.sorties import JobDays
from ..geo.sortie_formats import FORMATS, sortie_file, sorties_summary
from ..geo.sortie_plan import SortiePlan
from .atomic import write_bytes_atomically
from .bidding import JobBid, job_bid, job_sorties
from .client_price import client_price
from .job_figures import job_block_figures
from .project import Project
from ..textformat import counted


def job_json(project: Project, project_file: str | os.PathLike[str] | None = None,
             resolution: int | None = None) -> dict[str, Any] | None:
    """``evaluate --json``'s ``job``: the sorties' totals (with a base) and the job's bid, with the client's
    price (``bid.client``, what the proposal prints: SPEC §21) as each scenario's; None without a job.

    With ``resolution`` each block also gets its figures (`job_figures`): over its polygon, and over its
    DEM when it names one (``project_file`` locates a relative DEM path)."""
    if project.job is None or not project.job.blocks:
        return None
    result = job_bid(project)
    data: dict[str, Any] = sorties_summary(result.sorties) if result.sorties is not None else {"sorties": None}
    data.pop("sorties", None)
    data["blocks"] = [{"name": name, "scenario": scenario, "lines": lines, "line_km": round(line_km, 6),
                       "area_km2": round(area, 6)} for name, scenario, lines, line_km, area in result.blocks]
    if resolution is not None:
        for entry, figures in zip(data["blocks"], job_block_figures(project, project_file, resolution)):
            entry.update(figures.to_json())
    data["bid"] = bid_json(result)
    data["bid"]["client"] = client_price(result.bid, project.bid).to_json()  # SPEC §21, as each scenario's
    return data


def bid_json(result: JobBid) -> dict[str, Any]:
    bid = result.bid
    return {
        "lines": bid.lines, "line_km": bid.line_km, "flight_hours": bid.flight_hours,
        "items": {item.key: {"quantity": item.quantity, "unit": item.unit, "rate": item.rate, "amount": item.amount}
                  for item in bid.items},
        "collection": bid.collection, "reduction": bid.reduction, "subtotal": bid.subtotal,
        "contingency": bid.contingency, "total": bid.total, "price": bid.price, "tax": bid.tax,
        "grand_total": bid.grand_total,
    }


def days_words(days: JobDays) -> str:
    """The job's days as every report words them: flying days, days on site, standby days, crew days."""
    return (f"{counted(days.flying_days, 'flying day')}, {counted(days.days_on_site, 'day')} on site, "
            f"{counted(days.standby_days, 'standby day')}, {counted(float(days.crew_days), 'crew day')}")


def order_words(plan: SortiePlan) -> str:
    """Which flying order the sorties fly, and what a shorter one saved (SPEC §17: "say which")."""
    if plan.order == "shorter":
        return (f"Flown in a shorter order than the file's: {plan.file_order_hours - plan.flight_hours:.2f} flight "
                f"hours less than its {plan.file_order_hours:.2f} h (line numbers are the plan's)")
    return "Flown in the file's order: the blocks one after the other, each block's lines as planned"


def sorties_table(plan: SortiePlan) -> str:
    """The ``sorties`` command's text: one row a sortie, then the days."""
    rows = [f"{'Sortie':>6} {'Day':>4} {'Lines':>5} {'Ferry out':>9} {'Between':>8} {'On line':>8} {'Turns':>6} "
            f"{'Ferry back':>10} {'Flight':>7} {'Left':>6}  Blocks and lines"]
    for s in plan.sorties:
        blocks: dict[str, list[int]] = {}
        for index in s.lines:
            blocks.setdefault(plan.lines[index].block, []).append(plan.lines[index].line)
        which = "; ".join(f"{name} {numbers[0]}–{numbers[-1]}" if len(numbers) > 1 else f"{name} {numbers[0]}"
                          for name, numbers in blocks.items())
        rows.append(f"{s.number:>6} {s.day:>4} {len(s.lines):>5} {s.ferry_out_h:>8.2f}h {s.transfer_h:>7.2f}h "
                    f"{s.on_line_h:>7.2f}h {s.turns_h:>5.2f}h {s.ferry_back_h:>9.2f}h {s.flight_h:>6.2f}h "
                    f"{s.reserve_left_h:>5.2f}h  {which}")
    days = plan.days
    rows.append(f"{counted(len(plan.sorties), 'sortie')}, {plan.flight_hours:.2f} flight hours ({plan.ferry_hours:.2f} h ferry, "
                f"{plan.on_line_hours:.2f} h on line, {plan.turn_hours:.2f} h turns); turn radius "
                f"{plan.turn_radius_m / 1000:.2f} km")
    rows.append(order_words(plan))
    rows.append(days_words(days))
    return "\n".join(rows)


def write_sorties(project: Project, output: Path) -> SortiePlan:
    """Write the job's sorties to ``output`` in the format of its extension (`geo.sortie_formats.FORMATS`).

    Raises
    ------
    PlanError
        No job with a base, a line no sortie can fly, an extension that is not a format, a file not written.
    """
    check_sorties_file(output)
    plan = job_sorties(project)
    write_sortie_plan(project, plan, output)
    return plan


def check_sorties_file(output: Path, field: str = "--output") -> None:
    """Refuse an extension that is not a sorties format (`PlanError` on ``field``)."""
    if output.suffix.lower() not in FORMATS:
        raise PlanError(field, str(output), "the format follows the extension: " + ", ".join(FORMATS))


def write_sortie_plan(project: Project, plan: SortiePlan, output: Path, field: str = "--output") -> None:
    """``plan`` (the job's sorties, already planned) written to ``output`` in the format of its extension.

    Raises
    ------
    PlanError
        An extension that is not a format, a file not written (on ``field``).
    """
    check_sorties_file(output, field)
    assert project.job is not None
    data = sortie_file(plan, project.job.aircraft.ferry_speed_kmh, output.suffix.lower(), f"{project.name}: sorties")
    try:
        write_bytes_atomically(output, data)
    except OSError as error:
        raise PlanError(field, str(output), f"cannot write: {error.strerror or error}") from None
