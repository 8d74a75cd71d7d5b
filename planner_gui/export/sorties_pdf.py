"""The proposal's page for a job flown from a base (SPEC §17): its blocks, sorties and days on site."""

from __future__ import annotations

from typing import Any, Callable

from reportlab.lib.units import mm
from reportlab.platypus import Paragraph, Table, TableStyle

from ..project.bidding import JobBid
from ..project.sortie_files import order_words
from ..project.project import Project
from ..textformat import counted


def job_story(project: Project, result: JobBid, styles: dict[str, Any], grid_style: Callable[[], TableStyle],
              text: Callable[[str], str]) -> list:
    """Flowables of the job page: what is flown from where, the sorties' table and the days (the pdf module's
    ``styles``, ``grid_style`` and ``text`` keep the proposal's look)."""
    job = project.job
    plan = result.sorties
    if job is None or job.base is None or plan is None:
        return []
    aircraft, days = job.aircraft, plan.days
    story: list = [Paragraph(text(f"The job: {counted(len(job.blocks), 'block')} flown from {job.base.name}"), styles["title"]),
                   Paragraph(text(
                       f"{aircraft.name}: {aircraft.true_airspeed_kmh:,.0f} km/h on line, {aircraft.ferry_speed_kmh:,.0f}"
                       f" km/h ferry, endurance {aircraft.endurance_h:g} h with {aircraft.reserve_h:g} h reserve, turns "
                       f"banked {aircraft.bank_deg:g}° (radius {plan.turn_radius_m / 1000:.1f} km)."), styles["body"])]
    rows = [["Block", "Scenario", "Lines", "Line-km", "Area (km²)"]]
    rows += [[Paragraph(text(n), styles["body"]), Paragraph(text(s), styles["body"]), f"{lines}", f"{km:,.0f}",
              f"{area:,.0f}"] for n, s, lines, km, area in result.blocks]
    blocks = Table(rows, hAlign="LEFT", repeatRows=1, colWidths=[45 * mm, 70 * mm, 15 * mm, 22 * mm, 24 * mm])
    blocks.setStyle(grid_style())
    story += [Paragraph("Blocks", styles["heading"]), blocks, Paragraph("Sorties", styles["heading"])]
    rows = [["Sortie", "Day", "Lines", "Ferry (h)", "On line (h)", "Turns (h)", "Flight (h)", "Left (h)"]]
    for s in plan.sorties:
        rows.append([f"{s.number}", f"{s.day}", f"{len(s.lines)}", f"{s.ferry_h:.2f}", f"{s.on_line_h:.2f}",
                     f"{s.turns_h:.2f}", f"{s.flight_h:.2f}", f"{s.reserve_left_h:.2f}"])
    rows.append(["Total", "", f"{len(plan.lines)}", f"{plan.ferry_hours:.2f}", f"{plan.on_line_hours:.2f}",
                 f"{plan.turn_hours:.2f}", f"{plan.flight_hours:.2f}", ""])
    sorties = Table(rows, hAlign="LEFT", repeatRows=1)
    sorties.setStyle(grid_style())
    story.append(sorties)
    story.append(Paragraph(text(
        f"{counted(len(plan.sorties), 'sortie')} over {counted(days.flying_days, 'flying day')}, at most "
        f"{counted(job.days.sorties_per_day, 'sortie')} and {counted(float(job.days.max_flight_h_per_day), 'flight hour')} "
        f"a day. With {job.days.flyable_share:.0%} of days flyable, {counted(days.days_on_site, 'day')} on site "
        f"({days.standby_days} standby), plus {counted(float(job.days.mobilisation_days), 'mobilisation day')}: "
        f"{counted(float(days.crew_days), 'crew day')}. {order_words(plan)}."), styles["body"]))
    return story
