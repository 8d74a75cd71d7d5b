"""The proposal's page for a job (SPEC §17): its blocks with their accuracy, and from a base its sorties and
days on site."""

from __future__ import annotations

from typing import Any, Callable, Sequence

from reportlab.lib.units import mm
from reportlab.platypus import Paragraph, Table, TableStyle

from ..project.bidding import JobBid
from ..project.job_figures import BlockAccuracy
from ..project.sortie_files import order_words
from ..project.project import Project
from ..textformat import counted


def job_story(project: Project, result: JobBid, accuracy: Sequence[BlockAccuracy], styles: dict[str, Any],
              grid_style: Callable[..., TableStyle], text: Callable[[str], str], share: Callable[[float], str]) -> list:
    """Flowables of the job page: what is flown from where, each block with its accuracy (``accuracy``, page 1's),
    and with a base the sorties' table and the days (the pdf module's ``styles``, ``grid_style``, ``text`` and
    ``share`` keep the proposal's look and its shares rounded down)."""
    job = project.job
    if job is None or not job.blocks:
        return []
    plan = result.sorties
    where = f" flown from {job.base.name}" if job.base is not None else ""
    story: list = [Paragraph(text(f"The job: {counted(len(job.blocks), 'block')}{where}"), styles["title"])]
    if plan is not None:
        aircraft = job.aircraft
        story.append(Paragraph(text(
            f"{aircraft.name}: {aircraft.true_airspeed_kmh:,.0f} km/h on line, {aircraft.ferry_speed_kmh:,.0f}"
            f" km/h ferry, endurance {aircraft.endurance_h:g} h with {aircraft.reserve_h:g} h reserve, turns "
            f"banked {aircraft.bank_deg:g}° (radius {plan.turn_radius_m / 1000:.1f} km)."), styles["body"]))
    else:
        bid = project.bid
        story.append(Paragraph(text(
            f"No base airport: the job is priced with the typed transit ({bid.transit_time_h:g} h for the job) and "
            f"turn time ({bid.turn_time_min:g} min a line), as the price on page 1."), styles["body"]))
    by_name = {block.name: block for block in accuracy}
    rows = [["Block", "Scenario", "Lines", "Line-km", "Area (km²)", "Stereo", "Within req."]]
    rows += [[Paragraph(text(n), styles["body"]), Paragraph(text(s), styles["body"]), f"{lines}", f"{km:,.0f}",
              f"{area:,.0f}", share(by_name[n].stereo_share), share(by_name[n].share_within_requirement)]
             for n, s, lines, km, area in result.blocks]
    blocks = Table(rows, hAlign="LEFT", repeatRows=1,
                   colWidths=[36 * mm, 56 * mm, 12 * mm, 17 * mm, 20 * mm, 16 * mm, 21 * mm])
    blocks.setStyle(grid_style(right_from=2))
    story += [Paragraph("Blocks", styles["heading"]), blocks,
              Paragraph(text("Stereo and within the requirement: shares of each block, its own scenario's σz "
                             "(Graham 1975) over its DEM when it names one (shadow and layover failing), else over "
                             "its polygon's flat ground."), styles["small"])]
    if plan is None:
        return story
    days = plan.days
    story.append(Paragraph("Sorties", styles["heading"]))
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
