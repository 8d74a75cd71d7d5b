"""The PDF proposal a client receives (reportlab; no Qt): the Summary, the offered option, the options compared.

Pages, A4:

1. **Summary** (SPEC §14, §21): the client block and the work (offered
   option, area, location), the scope and the plan's figures (altitude,
   spacing, lines, line-km, hours; days on site and sorties with a job), the
   accuracy statement (RMSEz over the block, its ASPRS 2023 class, the legacy
   figures, the low-confidence areas, the verification assumed), the client's
   price (`project.client_price`: contingency and margin in the rates, the
   amounts as printed adding up), deliverables, validity and payment terms,
   assumptions and exclusions, a signature block.
2. **The offered option**: its σz picture (`heatmap.render_sigma_png`, the
   workbook's colour scale), σz across the region (profile) and the block's
   flight lines to scale (plan: north up for a located block, north arrow,
   scale bar, legend, line numbers).
3. **Accuracy over the terrain**, only when the project has a DEM (SPEC §12):
   the offered option's figures over the DEM and its terrain map
   (`terrain_picture`, the workbook's), with the assumptions.
4. **The options compared**: the options offered to the client (the
   scenarios' ``offer_to_client``), their accuracy and price, and with a DEM
   their figures over the terrain.

Every figure is the planner's (`core.cost.bid_cost`, `core.evaluation.evaluate`,
`project.terrain.scenario_terrain`), the same as the workbook gives for the same inputs.
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence
from xml.sax.saxutils import escape

from reportlab.graphics.charts.lineplots import LinePlot
from reportlab.graphics.shapes import Drawing, Line, Polygon, Rect, String
from reportlab.lib import colors
from reportlab.lib.enums import TA_RIGHT
from reportlab.lib.pagesizes import A4
from reportlab.lib.styles import ParagraphStyle
from reportlab.lib.units import mm
from reportlab.pdfbase import pdfmetrics
from reportlab.pdfbase.ttfonts import TTFont
from reportlab.platypus import (CondPageBreak, Image, KeepTogether, PageBreak, Paragraph, SimpleDocTemplate, Spacer, Table,
                                TableStyle)

from ..core.cost import BidCost, block_plan
from ..core.evaluation import Evaluation, evaluate
from ..core.geometry import combination_label
from ..core.plan_error import PlanError
from ..core.standards import requirement_statement
from ..geo.layout import located_plan
from ..project.atomic import write_bytes_atomically
from ..geo.crs import to_wgs84
from ..geo.formats import line_records
from ..project.accuracy_statement import VERIFICATION, accuracy_statement, class_words, rmse_label, rmse_where
from ..project.bidding import block_result, job_bid, job_sorties, scenario_bid
from ..project.client_price import MONEY_DECIMALS, ClientPrice, client_price, quantity_decimals
from .sorties_pdf import job_story
from ..project.fields import replace_unsafe
from ..project.job_figures import job_block_accuracy
from ..project.project import Project
from ..project.scenario import Scenario
from ..project.terrain import scenario_terrain
from ..terrain.dem import Dem
from ..terrain.evaluate import TerrainCancelled, TerrainFigures, TerrainResult
from .cancel import Cancelled, ExportCancelled, stop_if_cancelled
from ..textformat import relative_cost_text
from .excel import APP_NAME, CITATION, GridScale, offered_scenario, share_down
from .heatmap import image_size, render_sigma_png
from .map_furniture import scale_bar_length_m, scale_bar_words, true_north_deg
from .terrain_picture import mask_legend, sigma_legend, terrain_picture

Progress = Callable[[int, int], None]

# A font with σ, ≤ and ² (reportlab's built-in Helvetica has none of them), looked for where systems keep it.
FONT_FILES = (
    ("DejaVuSans.ttf", "DejaVuSans-Bold.ttf"),
    ("LiberationSans-Regular.ttf", "LiberationSans-Bold.ttf"),
    ("arial.ttf", "arialbd.ttf"),
    ("Arial.ttf", "Arial Bold.ttf"),
)
FONT_FOLDERS = (
    "/usr/share/fonts", "/usr/local/share/fonts", "/Library/Fonts", "/System/Library/Fonts",
    os.path.join(os.environ.get("WINDIR", r"C:\Windows"), "Fonts"),
)
BODY_FONT = "PlannerSans"
BOLD_FONT = "PlannerSans-Bold"
INK = colors.HexColor("#1E1E1E")
RULE = colors.HexColor("#BFBFBF")
HEADER = colors.HexColor("#D9E1F2")
FLAG_HEX = "#C00000"
FLAG = colors.HexColor(FLAG_HEX)


def _find_font(name: str) -> str | None:
    for folder in FONT_FOLDERS:
        if not os.path.isdir(folder):
            continue
        for root, _dirs, files in os.walk(folder):
            if name in files:
                return os.path.join(root, name)
    return None


_FONTS: tuple[str, str] | None = None


def _fonts() -> tuple[str, str]:
    """(body, bold) font names: a system TrueType font with σ when there is one, else Helvetica."""
    global _FONTS
    if _FONTS is None:
        _FONTS = ("Helvetica", "Helvetica-Bold")
        for regular, bold in FONT_FILES:
            regular_path, bold_path = _find_font(regular), _find_font(bold)
            if regular_path and bold_path:
                try:
                    pdfmetrics.registerFont(TTFont(BODY_FONT, regular_path))
                    pdfmetrics.registerFont(TTFont(BOLD_FONT, bold_path))
                except Exception:  # noqa: BLE001 - a damaged font file: try the next
                    continue
                _FONTS = (BODY_FONT, BOLD_FONT)
                break
    return _FONTS


def _text(value: str) -> str:
    """User text for a Paragraph: XML-escaped, line breaks kept; sigma spelt out without a Unicode font."""
    text = escape(replace_unsafe(str(value))).replace("\n", "<br/>")
    if _fonts()[0] == "Helvetica":
        text = (text.replace("σ", "sigma ").replace("≤", "<=").replace("²", "2").replace("×", "x")
                .replace("″", '"'))
    return text


def _styles() -> dict[str, ParagraphStyle]:
    body, bold = _fonts()
    base = ParagraphStyle("body", fontName=body, fontSize=9, leading=11.5, textColor=INK)
    return {
        "body": base,
        "small": ParagraphStyle("small", parent=base, fontSize=7.5, leading=9.5, textColor=colors.HexColor("#595959")),
        "title": ParagraphStyle("title", parent=base, fontName=bold, fontSize=15, leading=19, spaceAfter=2),
        "heading": ParagraphStyle("heading", parent=base, fontName=bold, fontSize=10.5, leading=13, spaceBefore=4,
                                  spaceAfter=1.5),
        "bold": ParagraphStyle("bold", parent=base, fontName=bold),
        "right": ParagraphStyle("right", parent=base, alignment=TA_RIGHT),
        "flag": ParagraphStyle("flag", parent=base, fontName=bold, textColor=FLAG),
    }


def _money(value: float) -> str:
    """Money as printed: with cents (`project.client_price` rounds it so)."""
    return f"{value:,.{MONEY_DECIMALS}f}" if math.isfinite(value) else "—"


def _metres(value: float) -> str:
    return f"{value:,.1f}" if math.isfinite(value) else "—"


def _share(value: float) -> str:
    shown = share_down(value)
    return "—" if shown is None else f"{shown * 100:.1f} %"


def _fraction(value: float) -> str:
    """A share to the nearest 0.1 %, as the workbook shows shadow, layover and no stereo (not a claim, so not
    rounded down like `_share`)."""
    if not math.isfinite(value):
        return "—"
    return "< 0.1 %" if 0.0 < value < 0.0005 else f"{value * 100:.1f} %"  # some, never shown as none


def _pct(value: float) -> str:
    return f"{value:g}\u00a0%"


def _plain(value: float) -> str:
    """A length without trailing zeros: 3, 12.5, 1,000."""
    return f"{value:,.2f}".rstrip("0").rstrip(".")


@dataclass(frozen=True)
class ProposalTerrain:
    """The proposal's figures over the project's DEM (SPEC §12): every option's, and the offered one's map."""

    figures: tuple[TerrainFigures, ...]
    """Each scenario's figures, in project order."""
    offered: TerrainResult
    """The offered scenario's σz and masks over the DEM (``offered.dem``)."""


def proposal_terrain(project: Project, dem: Dem, offered: int | None, evaluations: Sequence[Evaluation],
                     progress: Callable[[int], None] | None = None,
                     cancelled: Cancelled | None = None) -> tuple[int, ProposalTerrain]:
    """Every scenario over ``dem`` by `scenario_terrain` (as the workbook and ``evaluate --json``), and the
    offered scenario: ``offered``, or `excel.offered_scenario` judged over the DEM when None.  Only the
    offered scenario's whole result is kept (the others' grids are dropped once their figures are taken;
    a default offer is computed once more once known); ``progress(done)`` after each scenario; ``cancelled()``
    True stops with `ExportCancelled`.

    Raises
    ------
    PlanError
        The DEM does not cover the block and a scenario's swaths (the message names the file).
    ExportCancelled
        ``cancelled()`` returned True.
    """
    figures: list[TerrainFigures] = []
    offered_result: TerrainResult | None = None
    def over_dem(index: int) -> TerrainResult:
        try:
            return scenario_terrain(project, index, dem, cancelled=cancelled)
        except TerrainCancelled:
            raise ExportCancelled() from None

    for index in range(len(project.scenarios)):
        result = over_dem(index)
        figures.append(result.figures)
        if index == offered:
            offered_result = result
        if progress is not None:
            progress(index + 1)
    if offered is None:
        offered = offered_scenario(project, evaluations, figures)
        assert offered is not None
        offered_result = over_dem(offered)
    assert offered_result is not None
    return offered, ProposalTerrain(tuple(figures), offered_result)


def export_proposal(
    project: Project,
    path: str | os.PathLike[str],
    resolution: int = 64,
    progress: Progress | None = None,
    offered: int | None = None,
    dem: Dem | None = None,
    cancelled: Cancelled | None = None,
    project_file: str | os.PathLike[str] | None = None,
) -> int | None:
    """Write the project's bid as a PDF proposal, atomically; return the scenario (0-based) it offers (None: a
    project of images scenarios only, whose proposal is their page).

    Parameters
    ----------
    project : Project
        The scenarios and the bid inputs (the texts of the client block too).
    path : path-like
        The PDF to write; replaced only once the new file is complete.
    resolution : int
        Samples per axis of each scenario's evaluation region.
    progress : callable, optional
        Called as ``progress(done, total)`` as scenarios are evaluated (then over the DEM), ``done ==
        total - 1`` while the pages are laid out and saved.
    offered : int, optional
        The scenario (0-based) offered; by default `excel.offered_scenario`
        picks it (the bid's offered option, else the cheapest that meets the
        requirement), as the app and the command line both do.
    dem : Dem, optional
        The project's DEM (`planner_gui.project.terrain.project_dem`), as for
        the workbook: the Summary's accuracy statement adds the offered
        option's figures over the terrain, a page its figures and terrain map,
        and the comparison every option's figures.  Without it the proposal
        has no terrain section.
    cancelled : callable, optional
        Looked at between the steps: True stops with `ExportCancelled`, the file untouched.
    project_file : path-like, optional
        The project's file: a job's blocks' DEMs (relative to it) judge their accuracy statements.

    Raises
    ------
    PlanError
        The project has no scenario to offer; the DEM does not cover the block
        and a scenario's swaths; a job's block's DEM cannot be read.
    OSError
        The file cannot be written.
    ExportCancelled
        ``cancelled()`` returned True.
    """
    scenarios = list(project.scenarios)
    if not scenarios and project.images:  # images scenarios only (SPEC §20): their page is the proposal
        write_bytes_atomically(Path(path), _images_only_bytes(project))
        return None
    if not scenarios:
        raise PlanError("scenarios", 0, "a proposal needs at least one scenario to offer")
    report = progress or (lambda _done, _total: None)
    with_terrain = dem is not None and project.block is not None
    total_steps = len(scenarios) * (2 if with_terrain else 1) + 1
    evaluations: list[Evaluation] = []
    report(0, total_steps)
    for index, scenario in enumerate(scenarios):
        stop_if_cancelled(cancelled)
        evaluations.append(evaluate(scenario, resolution, project.bid.block))
        report(index + 1, total_steps)
    chosen = offered if offered is not None and 0 <= offered < len(scenarios) else None
    terrain = None
    if with_terrain:
        chosen, terrain = proposal_terrain(project, dem, chosen, evaluations,
                                           lambda done: report(len(scenarios) + done, total_steps), cancelled)
    elif chosen is None:
        chosen = offered_scenario(project, evaluations)
    assert chosen is not None
    stop_if_cancelled(cancelled)
    data = proposal_bytes(project, evaluations, chosen, terrain, project_file)
    stop_if_cancelled(cancelled)
    write_bytes_atomically(Path(path), data)
    report(total_steps, total_steps)
    return chosen


def proposal_bytes(project: Project, evaluations: Sequence[Evaluation], offered: int,
                   terrain: ProposalTerrain | None = None,
                   project_file: str | os.PathLike[str] | None = None) -> bytes:
    """The proposal's PDF file for already evaluated scenarios (see `export_proposal`); ``terrain`` adds the
    figures over the project's DEM (`proposal_terrain`); ``project_file`` locates a job's blocks' DEMs."""
    styles = _styles()
    buffer = io.BytesIO()
    title = replace_unsafe(f"Proposal: {project.name}")
    document = SimpleDocTemplate(buffer, pagesize=A4, leftMargin=16 * mm, rightMargin=16 * mm, topMargin=16 * mm,
                                 bottomMargin=16 * mm, title=title, author=APP_NAME,
                                 subject="Radar stereo mapping flight plan and bid", creator=APP_NAME)
    scenario = project.scenarios[offered]
    evaluation = evaluations[offered]
    # A job is priced as a job, from a base or not (each block its own scenario: `evaluate`'s job.bid).
    job = job_bid(project) if _is_job(project) else None
    cost = job.bid if job is not None else scenario_bid(scenario, project.bid, project.block)
    # A job: each block's statement, over its DEM when it names one (page 1 and the job page).
    accuracy = job_block_accuracy(project, project_file, len(evaluation.sigma_z_m)) if job is not None else None
    story: list = []
    story += _summary_page(project, scenario, evaluation, cost, styles,
                           terrain.offered if terrain is not None else None, document.width, accuracy)
    if job is not None:  # the job's blocks, their accuracy, its sorties and days, priced on page 1
        story.append(PageBreak())
        story += job_story(project, job, accuracy, styles, _grid_style, _text, _share)
    else:  # one option flown on the project's block: its page (and over the DEM, its terrain page)
        # A summary that runs a little over page 1 shares page 2 with the option, never a page of its own.
        story.append(CondPageBreak(OPTION_PAGE_HEIGHT))
        story += _option_page(project, offered, scenario, evaluation, styles, document.width)
        if terrain is not None:
            story.append(PageBreak())
            story += _terrain_page(project, offered, terrain.offered, styles, document.width)
    imagery = _images_figures(project)
    story.append(PageBreak())
    story += _comparison_page(project, evaluations, offered, styles, terrain, imagery)
    if imagery:
        story.append(PageBreak())
        story += _images_page(project, styles, imagery)
    return _build(document, buffer, story, project)


def _images_figures(project: Project) -> list:
    if not project.images:
        return []
    from ..project.images import images_figures

    return images_figures(project)


def _images_page(project: Project, styles: dict[str, ParagraphStyle], figures: list | None = None) -> list:
    from .images_pdf import images_story

    return images_story(project, _images_figures(project) if figures is None else figures, styles, _grid_style,
                        _text)


def _images_only_bytes(project: Project) -> bytes:
    """A proposal of images scenarios only: the title, the scope and their page."""
    styles = _styles()
    buffer = io.BytesIO()
    document = SimpleDocTemplate(buffer, pagesize=A4, leftMargin=16 * mm, rightMargin=16 * mm, topMargin=16 * mm,
                                 bottomMargin=16 * mm, title=replace_unsafe(f"Proposal: {project.name}"),
                                 author=APP_NAME, subject="Radar stereo mapping from satellite images", creator=APP_NAME)
    story: list = [Paragraph(_text(f"Proposal: {project.name}"), styles["title"])]
    if project.bid.scope.strip():
        story += [Paragraph("Scope", styles["heading"]), Paragraph(_text(project.bid.scope), styles["body"])]
    story += _images_page(project, styles)
    return _build(document, buffer, story, project)


def _build(document: SimpleDocTemplate, buffer: io.BytesIO, story: list, project: Project) -> bytes:
    """Lay the story out with the page decoration (the project's name, the page number): the PDF's bytes."""
    footer_font = _fonts()[0]

    def decorate(canvas, doc) -> None:  # noqa: ANN001 - reportlab's callback
        canvas.saveState()
        canvas.setFont(footer_font, 7.5)
        canvas.setFillColor(colors.HexColor("#595959"))
        name = replace_unsafe(project.name)
        canvas.drawString(doc.leftMargin, A4[1] - 10 * mm, name[:120])
        canvas.drawRightString(A4[0] - doc.rightMargin, 9 * mm, f"page {doc.page}")
        canvas.restoreState()

    document.build(story, onFirstPage=decorate, onLaterPages=decorate)
    return buffer.getvalue()


def _grid_style(header_rows: int = 1, right_from: int = 1) -> TableStyle:
    body, bold = _fonts()
    header = [("FONTNAME", (0, 0), (-1, header_rows - 1), bold),
              ("BACKGROUND", (0, 0), (-1, header_rows - 1), HEADER)] if header_rows else []
    return TableStyle([
        ("FONTNAME", (0, 0), (-1, -1), body),
        ("FONTSIZE", (0, 0), (-1, -1), 8.5),
        *header,
        ("ALIGN", (right_from, 0), (-1, -1), "RIGHT"),
        ("LINEBELOW", (0, 0), (-1, -1), 0.3, RULE),
        ("VALIGN", (0, 0), (-1, -1), "MIDDLE"),
        ("TOPPADDING", (0, 0), (-1, -1), 1.6),
        ("BOTTOMPADDING", (0, 0), (-1, -1), 1.6),
    ])


@dataclass(frozen=True)
class JobSchedule:
    """Days on site and sorties of the project's job (SPEC §17)."""

    days_on_site: int
    sorties: int


def job_schedule(project: Project) -> JobSchedule | None:
    """The job's days on site and sorties for page 1 (SPEC §17, §21), or None when the project has no job
    flown from a base (then page 1 omits them)."""
    if project.job is None or project.job.base is None:
        return None
    plan = job_sorties(project)
    return JobSchedule(plan.days.days_on_site, len(plan.sorties))


DEFAULT_SCOPE = ("Stereo radar mapping of the block: the flight lines below flown and imaged, the images "
                 "reduced to elevations by radargrammetry.")
DEFAULT_DELIVERABLES = ("Radar images of every flight line; the elevation model of the block with its σz map; "
                        "the flight lines as flown (GeoJSON, KML); an accuracy report against the checkpoints.")
NO_PAYMENT_TERMS = "To be agreed."


def _location(project: Project) -> tuple[str, str]:
    """(area, location) of the block in words."""
    bid = project.bid
    if project.block is None:
        return (f"{bid.block_length_m * bid.block_width_m / 1e6:,.1f} km² ({bid.block_length_m / 1000:,.1f} km "
                f"along the lines × {bid.block_width_m / 1000:,.1f} km)", "not located (a block of that size)")
    frame = project.block.frame
    centre = frame.polygon_en.centroid
    lon, lat = to_wgs84(project.block.crs, centre.x, centre.y)
    return (f"{frame.area_km2:,.1f} km² (area of interest; extent {frame.length_m / 1000:,.1f} × "
            f"{frame.width_m / 1000:,.1f} km)",
            f"centred at {abs(lat):.4f}° {'N' if lat >= 0 else 'S'}, {abs(lon):.4f}° {'E' if lon >= 0 else 'W'} "
            f"({project.block.crs}); lines at {project.block.heading_deg:.1f}° grid heading")


def _plan_figures(project: Project, scenario: Scenario, evaluation: Evaluation, cost: BidCost) -> list[list[str]]:
    """The plan's figures for page 1: a header row and a row of values (days on site and sorties with a job)."""
    mode = evaluation.mode
    altitude = f"{scenario.altitude_m:,.0f} m"
    if mode.applies("altitude2_m") and scenario.altitude2_m is not None:
        altitude += f" and {scenario.altitude2_m:,.0f} m"
    heads = ["Altitude", "Line spacing", "Lines", "Line-km", "Flight hours"]
    spaced = mode.applies("spacing_m") and scenario.spacing_m is not None
    values = [altitude, f"{scenario.spacing_m / 1000:,.1f} km" if spaced else "—",
              f"{cost.lines:,}", f"{cost.line_km:,.0f}", f"{cost.flight_hours:,.1f} h"]
    if _is_job(project):  # each block its own altitude and spacing (the job's page): the job's totals here
        heads, values = ["Blocks"] + heads[2:], [f"{len(project.job.blocks):,}"] + values[2:]
    schedule = job_schedule(project)
    if schedule is not None:
        heads += ["Days on site", "Sorties"]
        values += [f"{schedule.days_on_site:,}", f"{schedule.sorties:,}"]
    return [heads, values]


def _summary_page(project: Project, scenario: Scenario, evaluation: Evaluation, cost: BidCost,
                  styles: dict[str, ParagraphStyle], terrain: TerrainResult | None = None,
                  width: float = 178 * mm, accuracy: Sequence | None = None) -> list:
    """Page 1 (SPEC §14, §21): who and what, the scope and the plan, the accuracy statement, the client's price,
    deliverables, validity, payment terms, assumptions, exclusions and the signatures."""
    bid = project.bid
    currency = _text(bid.currency)
    index = project.scenarios.index(scenario)
    story: list = [Paragraph(_text(f"Proposal: {project.name}"), styles["title"]),
                   Paragraph("Stereo radar mapping: the offered flight plan, its accuracy and its price.",
                             styles["small"]), Spacer(1, 2 * mm)]
    area, location = _location(project)
    client_rows = [("Client", bid.client), ("Reference", bid.project_reference), ("Revision", bid.revision),
                   ("Date", bid.date), ("Valid for", bid.validity), ("Prepared by", bid.prepared_by)]
    work_rows = [("Offered option", f"{client_numbers(project, index)[index]}. {scenario.name}"), ("Area", area),
                 ("Location", location)]
    if _is_job(project):  # each block flies its own scenario: no one option is flown
        job = project.job
        flown = ("the job's block, flying its own scenario (page 2)" if len(job.blocks) == 1 else
                 f"the job's {len(job.blocks)} blocks, each its own scenario (page 2)")
        work_rows = [("Flown", flown),
                     ("Area", f"{sum(b.located.frame.area_km2 for b in job.blocks):,.0f} km² in all")]

    def pairs(rows: list[tuple[str, str]], label_w: float, value_w: float) -> Table:
        table = Table([[Paragraph(k, styles["bold"]), Paragraph(_text(v) or "—", styles["body"])] for k, v in rows],
                      colWidths=[label_w, value_w], hAlign="LEFT")
        table.setStyle(TableStyle([("TOPPADDING", (0, 0), (-1, -1), 0.4), ("BOTTOMPADDING", (0, 0), (-1, -1), 0.4),
                                   ("LEFTPADDING", (0, 0), (-1, -1), 0), ("VALIGN", (0, 0), (-1, -1), "TOP")]))
        return table

    heads = Table([[pairs(client_rows, 25 * mm, 49 * mm), pairs(work_rows, 29 * mm, width - 105 * mm)]],
                  colWidths=[76 * mm, width - 76 * mm], hAlign="LEFT")
    heads.setStyle(TableStyle([("VALIGN", (0, 0), (-1, -1), "TOP"), ("LEFTPADDING", (0, 0), (-1, -1), 0)]))
    story.append(heads)

    story.append(Paragraph("Scope", styles["heading"]))
    story.append(Paragraph(_text(bid.scope) if bid.scope.strip() else _text(DEFAULT_SCOPE), styles["body"]))
    figures = _plan_figures(project, scenario, evaluation, cost)
    plan = Table([[Paragraph(_text(h), styles["bold"]) for h in figures[0]], [_text(v) for v in figures[1]]],
                 colWidths=[width / len(figures[0])] * len(figures[0]), hAlign="LEFT")
    plan.setStyle(_grid_style(right_from=len(figures[0])))
    story += [Spacer(1, 1 * mm), plan]

    if accuracy is not None:
        story += _job_accuracy_section(accuracy, styles)
    else:
        story += _accuracy_section(project, scenario, evaluation, styles, terrain, width)
    story += _price_table(client_price(cost, bid), currency, styles)

    def text_cell(heading: str, text: str) -> list:
        return [Paragraph(heading, styles["bold"]), Paragraph(_text(text) if text.strip() else "—", styles["body"])]

    validity = f"This price holds for {bid.validity.strip()}. " if bid.validity.strip() else ""
    terms = Table([
        [text_cell("Deliverables", bid.deliverables if bid.deliverables.strip() else DEFAULT_DELIVERABLES),
         text_cell("Validity and payment", validity + (bid.payment_terms if bid.payment_terms.strip()
                                                       else NO_PAYMENT_TERMS))],
        [text_cell("Assumptions", bid.assumptions), text_cell("Exclusions", bid.exclusions)]],
        colWidths=[width / 2, width / 2], hAlign="LEFT")
    terms.setStyle(TableStyle([("VALIGN", (0, 0), (-1, -1), "TOP"), ("LEFTPADDING", (0, 0), (-1, -1), 0),
                               ("RIGHTPADDING", (0, 0), (-1, -1), 3 * mm), ("TOPPADDING", (0, 0), (-1, -1), 2)]))
    story += [Spacer(1, 2 * mm), terms]

    signature = Table(
        [[Paragraph("For the contractor", styles["bold"]), "", Paragraph("Accepted for the client", styles["bold"]), ""]]
        + [[label, "", label, ""] for label in ("Signature", "Name", "Date")],
        colWidths=[22 * mm, 64 * mm, 22 * mm, 64 * mm], rowHeights=[12] + [16] * 3, hAlign="LEFT")
    signature.setStyle(TableStyle([
        ("SPAN", (0, 0), (1, 0)), ("SPAN", (2, 0), (3, 0)),
        ("FONTNAME", (0, 1), (-1, -1), _fonts()[0]), ("FONTSIZE", (0, 1), (-1, -1), 8.5),
        ("VALIGN", (0, 0), (-1, -1), "BOTTOM"),
        ("LINEBELOW", (1, 1), (1, -1), 0.4, INK), ("LINEBELOW", (3, 1), (3, -1), 0.4, INK),
    ]))
    story += [Spacer(1, 2 * mm), KeepTogether([signature])]
    return story


def _is_job(project: Project) -> bool:
    return project.job is not None and bool(project.job.blocks)


def _job_accuracy_section(accuracy: Sequence, styles: dict[str, ParagraphStyle]) -> list:
    """A job's accuracy statement (SPEC §17, §21): each block's, from the scenario it flies, over its DEM when
    it names one (`project.job_figures.job_block_accuracy`), else over its polygon."""
    rows = [["Block", "Scenario", "Over", "RMSEz (m)", "ASPRS (2023) class", "Within req."]]
    for block in accuracy:
        rows.append([Paragraph(_text(block.name), styles["body"]), Paragraph(_text(block.scenario), styles["body"]),
                     "its DEM" if block.over_dem else "its polygon", _metres(block.statement.rmse_z_m),
                     Paragraph(_text(class_words(block.statement)), styles["body"]),
                     _share(block.share_within_requirement)])
    table = Table(rows, hAlign="LEFT", repeatRows=1, colWidths=[30 * mm, 46 * mm, 19 * mm, 17 * mm, 46 * mm, 20 * mm])
    table.setStyle(_grid_style(right_from=3))
    story: list = [Paragraph("Accuracy of each block", styles["heading"]),
                   Paragraph(_text("Each block flies its own scenario; RMSEz = √(mean σz²) over the block's ground "
                                   "with stereo (over its DEM's cells, shadow and layover failing, when it names "
                                   "one), σz from Graham's (1975) model; ASPRS Positional Accuracy Standards for "
                                   "Digital Geospatial Data, Edition 2 (2023)."), styles["body"]),
                   Spacer(1, 1 * mm), table]
    if any(block.share_within_requirement < 1.0 for block in accuracy):
        story.append(Paragraph(_text("A block with less than all of it within the requirement does not meet it "
                                     "everywhere: see its share above."), styles["bold"]))
    story.append(Paragraph(_text(VERIFICATION), styles["small"]))
    return story


def _accuracy_section(project: Project, scenario: Scenario, evaluation: Evaluation,
                      styles: dict[str, ParagraphStyle], terrain: TerrainResult | None, width: float) -> list:
    """The accuracy statement (SPEC §21): RMSEz over the block, its ASPRS (2023) class, the legacy figures, the
    low-confidence areas and how it will be checked; two columns of figures."""
    block = block_result(scenario, evaluation, project.bid, project.block)  # over the polygon when located
    statement = accuracy_statement(scenario, evaluation, project.bid, project.block, terrain)
    where = rmse_where(statement.over_terrain)
    low = [f"no stereo {_fraction(statement.no_stereo_share)}"]
    if statement.shadow_share is not None:
        low += [f"shadow {_fraction(statement.shadow_share)}", f"layover {_fraction(statement.layover_share)}"]
    left = [
        # SPEC §16: which combination the figures are (the paper's is optimistic for n ≥ 3).
        ("Viewing mode", _text(f"{evaluation.mode.label}, {combination_label(scenario)}"
                               if evaluation.mode.combines_pairs(scenario) else evaluation.mode.label)),
        ("Required σz (1σ)", f"{_metres(scenario.required_sigma_z_m)} m"),
        (rmse_label(statement.over_terrain), f"<b>{_metres(statement.rmse_z_m)} m</b>"),
        ("Block with stereo", _share(block.stereo_share)),
    ]
    right = [
        ("NVA at 95 % (1.96 RMSEz)", f"{_metres(statement.nva_95_m)} m"),
        ("LE90 (1.6449 RMSEz)", f"{_metres(statement.le90_m)} m"),
        ("NMAS contour interval (3.29 RMSEz)", f"{_metres(statement.nmas_contour_interval_m)} m"),
        ("Mean σz over the region (1σ)", f"{_metres(evaluation.mean_sigma_z_m)} m"),
        ("Block within the requirement", _share(block.share_within_requirement)),
    ]
    if terrain is not None:
        right.append(("Within the requirement (DEM)", _terrain_share(terrain.figures)))

    def column(rows: list[tuple[str, str]], label_w: float, value_w: float) -> Table:
        table = Table([[Paragraph(_text(a), styles["body"]), Paragraph(b, styles["right"])] for a, b in rows],
                      colWidths=[label_w, value_w], hAlign="LEFT")
        style = _grid_style(header_rows=0)
        style.add("TOPPADDING", (0, 0), (-1, -1), 0.8)
        style.add("BOTTOMPADDING", (0, 0), (-1, -1), 0.8)
        table.setStyle(style)
        return table

    gap = 4 * mm
    left_w, right_w = width * 0.52 - gap, width * 0.48
    both = Table([[column(left, 44 * mm, left_w - 44 * mm), column(right, right_w - 22 * mm, 22 * mm)]],
                 colWidths=[left_w + gap, right_w], hAlign="LEFT")
    both.setStyle(TableStyle([("VALIGN", (0, 0), (-1, -1), "TOP"), ("LEFTPADDING", (0, 0), (-1, -1), 0),
                              ("RIGHTPADDING", (0, 0), (-1, -1), 0)]))
    story: list = [Paragraph("Accuracy of the offered option", styles["heading"]),
                   Paragraph(_text(f"Vertical accuracy: {class_words(statement)} {where}, ASPRS Positional Accuracy "
                                   "Standards for Digital Geospatial Data, Edition 2 (2023)."), styles["bold"]),
                   Paragraph(_text("Requirement stated as " + requirement_statement(scenario.requirement_source)),
                             styles["body"]),
                   Spacer(1, 1 * mm), both]
    if block.share_within_requirement < 1.0 or (terrain is not None
                                                 and terrain.figures.share_within_requirement < 1.0):
        story.append(Paragraph("The offered option does not meet the requirement over the whole block.",
                               styles["flag"]))
    notes = (f"Low-confidence areas (no usable stereo), shares of the block: {', '.join(low)}; outside the RMSEz "
             "and the class. RMSEz = √(mean σz²) over the block's points with stereo (Graham 1975 model, no bias). "
             + VERIFICATION + " Shares within the requirement rounded down to 0.1 %.")
    story.append(Paragraph(_text(notes), styles["small"]))
    return story


def _price_table(price: ClientPrice, currency: str, styles: dict[str, ParagraphStyle]) -> list:
    """The client's price (SPEC §21): the items as printed, each quantity × rate = amount, then the price (the
    sum of the amounts printed), the tax and the grand total; contingency and margin are in the rates."""
    body, bold = _fonts()
    rows = [["Line item", "Quantity", "Unit", f"Rate ({currency})", f"Amount ({currency})"]]
    for item in price.items:
        if item.is_share:
            rows.append([item.label, _money(item.quantity), item.unit, _pct(item.rate * 100.0), _money(item.amount)])
        else:
            quantity = f"{item.quantity:,.{quantity_decimals(item.unit)}f}"
            rows.append([item.label, quantity, item.unit, _money(item.rate), _money(item.amount)])
    totals = [("Price", "", price.price)] if price.tax_pct else []
    if price.tax_pct:
        totals.append(("Tax", _pct(price.tax_pct), price.tax))
    totals.append((f"Grand total ({currency})", "", price.grand_total))
    first_total = len(rows)
    rows += [[label, "", "", pct, _money(amount)] for label, pct, amount in totals]
    table = Table([[Paragraph(_text(c), styles["body"]) if j in (0, 2) and i else c for j, c in enumerate(row)]
                   for i, row in enumerate(rows)],
                  colWidths=[62 * mm, 24 * mm, 28 * mm, 28 * mm, 36 * mm], hAlign="LEFT", repeatRows=1)
    style = _grid_style()
    style.add("ALIGN", (2, 0), (2, -1), "LEFT")
    for index, (label, _pct_text, _amount) in enumerate(totals):
        if label == "Price" or label.startswith("Grand total"):
            style.add("FONTNAME", (0, first_total + index), (-1, first_total + index), bold)
    style.add("TOPPADDING", (0, 1), (-1, -1), 0.6)
    style.add("BOTTOMPADDING", (0, 1), (-1, -1), 0.6)
    style.add("LINEABOVE", (0, first_total), (-1, first_total), 0.8, INK)
    style.add("FONTSIZE", (0, len(rows) - 1), (-1, len(rows) - 1), 10.5)
    style.add("LINEBELOW", (0, len(rows) - 1), (-1, len(rows) - 1), 1.2, INK)
    table.setStyle(style)
    note = "Rates are all-inclusive; amounts are quantity × rate as printed, and the price is their sum."
    return [Paragraph("Price", styles["heading"]), table, Paragraph(note, styles["small"])]


def _terrain_share(terrain: TerrainFigures) -> str:
    """The Summary's figure over the DEM: the share within the requirement, red when it is not all of the
    block's cells."""
    share = _share(terrain.share_within_requirement)
    if terrain.share_within_requirement < 1.0:
        share = f'<font name="{_fonts()[1]}" color="{FLAG_HEX}">{share}</font>'
    return share


def _option_page(project: Project, offered: int, scenario: Scenario, evaluation: Evaluation,
                 styles: dict[str, ParagraphStyle], width: float) -> list:
    number = client_numbers(project, offered)[offered]
    story: list = [Paragraph(_text(f"The offered option: {number}. {scenario.name}"), styles["title"])]
    region = evaluation.mode.region(scenario)
    x_km = (region.start_m / 1000.0, region.stop_m / 1000.0)
    scale = GridScale.of(project.scenarios)
    png = render_sigma_png(evaluation.sigma_z_m, x_km, x_km if evaluation.is_2d else None,
                           levels=(scale.low, scale.high), required_m=scenario.required_sigma_z_m)
    pixels_w, pixels_h = image_size(png)
    # At most 120 mm wide and 80 mm high (a right angle's square region): the page keeps its plan.
    shown_w = min(width, 120 * mm, OPTION_MAP_HEIGHT * pixels_w / pixels_h)
    story.append(Paragraph("σz over the evaluation region (m, 1σ), the workbook's colour scale; the red mark "
                           "on the bar is the requirement.", styles["small"]))
    story.append(Image(io.BytesIO(png), width=shown_w, height=shown_w * pixels_h / pixels_w, hAlign="LEFT"))
    story.append(Paragraph("Profile: σz across the region", styles["heading"]))
    story.append(_profile_drawing(evaluation, scenario.required_sigma_z_m, width))
    story.append(KeepTogether([Paragraph("Plan: the block's flight lines", styles["heading"]),
                               _plan_drawing(scenario, project, width, styles)]))
    return story


OPTION_MAP_HEIGHT = 80 * mm
OPTION_PAGE_HEIGHT = 200 * mm  # the option's picture, profile and plan


def _profile_drawing(evaluation: Evaluation, required_m: float, width: float) -> Drawing:
    """σz (m) against the ground range (km) across the region: for right angle along its middle row."""
    x_km = evaluation.x_m / 1000.0
    sigma = evaluation.sigma_z_m[len(evaluation.sigma_z_m) // 2] if evaluation.is_2d else evaluation.sigma_z_m
    finite = [(float(x), float(s)) for x, s in zip(x_km, sigma) if math.isfinite(s)]
    height = 55 * mm
    drawing = Drawing(width, height)
    body = _fonts()[0]
    if len(finite) < 2:
        drawing.add(String(0, height / 2, "No stereo geometry across the region.", fontName=body, fontSize=9))
        return drawing
    plot = LinePlot()
    plot.x, plot.y, plot.width, plot.height = 38, 26, width - 60, height - 40
    top = max(max(s for _x, s in finite), required_m) * 1.1
    plot.data = [finite, [(finite[0][0], required_m), (finite[-1][0], required_m)]]
    plot.lines[0].strokeColor, plot.lines[0].strokeWidth = INK, 1.4
    plot.lines[1].strokeColor, plot.lines[1].strokeWidth = FLAG, 0.9
    plot.lines[1].strokeDashArray = (4, 2)
    plot.yValueAxis.valueMin, plot.yValueAxis.valueMax = 0, top
    plot.xValueAxis.valueMin, plot.xValueAxis.valueMax = finite[0][0], finite[-1][0]
    for axis in (plot.xValueAxis, plot.yValueAxis):
        axis.labels.fontName, axis.labels.fontSize = body, 7.5
    plot.xValueAxis.labelTextFormat = "%g"  # half-km ticks on a narrow region: 2.5, not 2
    plot.yValueAxis.labelTextFormat = "%.0f"
    drawing.add(plot)
    drawing.add(String(plot.x + plot.width / 2, 4, "x (km): ground range across track" +
                       (", middle row of the region" if evaluation.is_2d else " from line 1"),
                       fontName=body, fontSize=7.5, textAnchor="middle"))
    drawing.add(String(2, plot.y + plot.height + 4, "σz (m)" if body != "Helvetica" else "sigma z (m)",
                       fontName=body, fontSize=7.5))
    drawing.add(String(plot.x + plot.width, plot.y + plot.height * required_m / top + 2, "requirement",
                       fontName=body, fontSize=7, fillColor=FLAG, textAnchor="end"))
    return drawing


SET_COLOURS = {"A": colors.HexColor("#2A788E"), "B": colors.HexColor("#D9822B")}
BLOCK_FILL = colors.HexColor("#EEF3E6")
MAX_DRAWN_LINES = 400
MAX_LINE_LABELS = 40


def _plan_drawing(scenario: Scenario, project: Project, width: float,
                  styles: dict[str, ParagraphStyle]) -> Drawing | Paragraph:
    """The block and every flight line to scale, seen from above (SPEC §21): a located block in its planning
    CRS with north up (its true orientation; the arrow points to true north), an unlocated one with its lines
    up the page; line numbers, a scale bar, a north arrow (located) and a legend.  The lines are clipped to the
    polygon, as the bid counts them."""
    bid = project.bid
    try:
        plan = (block_plan(scenario, bid) if project.block is None
                else located_plan(scenario, project.block, bid.run_in_m))
    except PlanError as error:
        return Paragraph(_text(f"No plan: {error.rule}"), styles["body"])
    segments: list[tuple[float, float, float, float, str, int]] = []  # metres: x0, y0, x1, y1, set, number
    if project.block is None:
        length_m, width_m = bid.block_length_m, bid.block_width_m
        outline = [(0.0, 0.0), (width_m, 0.0), (width_m, length_m), (0.0, length_m), (0.0, 0.0)]
        for line in plan.lines:
            if line.set == "A":  # along the block's length, at ``across`` from its edge
                segments.append((line.across_m, line.start_m, line.across_m, line.end_m, "A", line.number))
            else:  # the crossing set runs across the block, at ``across`` along its length
                segments.append((line.start_m, line.across_m, line.end_m, line.across_m, "B", line.number))
        north = None
    else:  # easting / northing: north up
        frame = project.block.frame
        length_m, width_m = frame.length_m, frame.width_m
        outline = [(float(x), float(y)) for x, y in frame.polygon_en.exterior.coords]
        segments = [(r.start_easting, r.start_northing, r.end_easting, r.end_northing, r.set, r.line)
                    for r in line_records(plan)]
        north = _true_north_deg(project)
    xs = [x for x, _y in outline] + [v for seg in segments for v in (seg[0], seg[2])]
    ys = [y for _x, y in outline] + [v for seg in segments for v in (seg[1], seg[3])]
    x_min, x_max, y_min, y_max = min(xs), max(xs), min(ys), max(ys)
    height = 88 * mm
    legend_w = 44 * mm
    margin = 14
    plot_w, plot_h = width - legend_w - 2 * margin, height - 2 * margin - 20
    unit = min(plot_w / max(x_max - x_min, 1.0), plot_h / max(y_max - y_min, 1.0))  # points per metre
    left = margin + (plot_w - (x_max - x_min) * unit) / 2
    bottom = margin + 10 + (plot_h - (y_max - y_min) * unit) / 2

    def at(x: float, y: float) -> tuple[float, float]:
        return left + (x - x_min) * unit, bottom + (y - y_min) * unit

    drawing = Drawing(width, height)
    body, bold = _fonts()
    drawing.add(Polygon([v for x, y in outline for v in at(x, y)], fillColor=BLOCK_FILL, strokeColor=INK,
                        strokeWidth=0.6))
    drawn = segments if len(segments) <= MAX_DRAWN_LINES else []
    label_every = max(1, math.ceil(len(drawn) / MAX_LINE_LABELS))
    for count, (x0, y0, x1, y1, line_set, number) in enumerate(drawn):
        (a0, b0), (a1, b1) = at(x0, y0), at(x1, y1)
        drawing.add(Line(a0, b0, a1, b1, strokeColor=SET_COLOURS.get(line_set, INK), strokeWidth=0.9))
        if count % label_every == 0 or count == len(drawn) - 1:
            # The number at the line's start (where it is entered), just beyond it.
            dx, dy = a0 - a1, b0 - b1
            norm = math.hypot(dx, dy) or 1.0
            drawing.add(String(a0 + dx / norm * 6, b0 + dy / norm * 6 - 2.5, str(number), fontName=body,
                               fontSize=6, textAnchor="middle", fillColor=SET_COLOURS.get(line_set, INK)))
    _scale_bar(drawing, left, 4, unit, (x_max - x_min), body)
    legend_x = width - legend_w + 4
    if north is not None:
        _north_arrow(drawing, legend_x + 10, height - 34, north, bold)
    else:
        drawing.add(String(legend_x, height - 14, "Not located:", fontName=bold, fontSize=7))
        drawing.add(String(legend_x, height - 23, "no north; lines up the page", fontName=body, fontSize=7))
    y = height - 52
    sets = sorted({seg[4] for seg in segments})
    entries = [(SET_COLOURS.get(k, INK), f"Set {k} lines ({sum(seg[4] == k for seg in segments)})") for k in sets]
    entries.append((None, "Block" if project.block is None else "Area of interest"))
    for colour, words in entries:
        if colour is None:
            drawing.add(Rect(legend_x, y - 1, 10, 6, fillColor=BLOCK_FILL, strokeColor=INK, strokeWidth=0.6))
        else:
            drawing.add(Line(legend_x, y + 2, legend_x + 10, y + 2, strokeColor=colour, strokeWidth=1.4))
        drawing.add(String(legend_x + 14, y, words, fontName=body, fontSize=7))
        y -= 10
    drawing.add(String(legend_x, y, "Numbers: flying order,", fontName=body, fontSize=7))
    drawing.add(String(legend_x, y - 9, "at each line's start", fontName=body, fontSize=7))
    if not drawn and segments:
        drawing.add(String(legend_x, y - 20, f"{len(segments):,} lines: too many to draw", fontName=body,
                           fontSize=7))
    what = "block" if project.block is None else f"area of interest {project.block.frame.area_km2:,.1f} km², extent"
    drawing.add(String(margin, height - 8,
                       f"{len(plan.lines)} lines; {what} {length_m / 1000:,.1f} km along the lines × "
                       f"{width_m / 1000:,.1f} km across", fontName=body, fontSize=7.5))
    return drawing


def _true_north_deg(project: Project) -> float:
    """The direction of true north on the planning CRS's grid at the block's centroid (`true_north_deg`)."""
    centre = project.block.frame.polygon_en.centroid
    return true_north_deg(project.block.crs, centre.x, centre.y)


def _north_arrow(drawing: Drawing, x: float, y: float, bearing_deg: float, font: str) -> None:
    """An arrow to true north at (x, y), ``bearing_deg`` clockwise from the page's up."""
    size = 16.0
    angle = math.radians(bearing_deg)
    tip = (x + size * math.sin(angle), y + size * math.cos(angle))
    tail = (x - size * 0.3 * math.sin(angle), y - size * 0.3 * math.cos(angle))
    side = (math.cos(angle) * 4, -math.sin(angle) * 4)
    base = (x + size * 0.45 * math.sin(angle), y + size * 0.45 * math.cos(angle))
    drawing.add(Line(tail[0], tail[1], base[0], base[1], strokeColor=INK, strokeWidth=1.0))
    drawing.add(Polygon([tip[0], tip[1], base[0] + side[0], base[1] + side[1], base[0] - side[0],
                         base[1] - side[1]], fillColor=INK, strokeColor=INK, strokeWidth=0.5))
    drawing.add(String(tip[0] + 1.5 * math.sin(angle), tip[1] + 3 + 2 * math.cos(angle), "N", fontName=font,
                       fontSize=8, textAnchor="middle"))
    drawing.add(String(x + 12, y - 3, "true north", fontName=font, fontSize=6.5))


def _scale_bar(drawing: Drawing, x: float, y: float, unit: float, span_m: float, font: str) -> None:
    """A scale bar of a round length (1, 2 or 5 × 10ⁿ m) near a quarter of the drawn width, in two halves."""
    length_m = scale_bar_length_m(span_m)
    bar = length_m * unit
    for half in range(2):
        drawing.add(Rect(x + half * bar / 2, y + 6, bar / 2, 3, strokeColor=INK, strokeWidth=0.5,
                         fillColor=INK if half == 0 else colors.white))
    words = scale_bar_words(length_m)
    drawing.add(String(x, y - 1, "0", fontName=font, fontSize=6.5, textAnchor="middle"))
    drawing.add(String(x + bar, y - 1, words, fontName=font, fontSize=6.5, textAnchor="middle"))


TERRAIN_ASSUMPTIONS = (
    "Assumptions: first-order error propagation, as the rest of the model (Graham's equations, no second-order "
    "terms); the DEM is taken as the truth (its own errors and its resampling are not propagated; shadow and "
    "layover are as fine as its cells); straight rays, no atmospheric refraction or delay; the sensor at the "
    "line's altitude above the DEM's datum; terrain outside the DEM neither shadows nor lays over. Each cell of "
    "the block counts by the ground it covers. Shadow, layover and ground without a usable stereo pair fail the "
    "requirement and are left out of the mean σz and the LE90.")
MAP_MAX_WIDTH = 120 * mm
MAP_MAX_HEIGHT = 150 * mm


def _dem_grid(dem: Dem, sampled: int = 1) -> str:
    """The DEM's grid in words: columns × rows (of the file, when a window of it was read) and the cell size, in
    arc-seconds and metres for degrees (``dem`` a grid of every ``sampled``-th cell a side: the file's cell)."""
    if sampled > 1:
        dem = dataclasses.replace(dem, dx=dem.dx / sampled, dy=dem.dy / sampled)
    rows, cols = dem.whole_shape or dem.shape
    east_m, north_m = dem.cell_size_m()
    if dem.is_geographic:
        return (f"{cols:,} × {rows:,} cells of {_plain(dem.dx * 3600)}″ × {_plain(dem.dy * 3600)}″ "
                f"(about {east_m:,.0f} × {north_m:,.0f} m)")
    return f"{cols:,} × {rows:,} cells of {_plain(east_m)} × {_plain(north_m)} m"


def _dem_name(dem: Dem) -> str:
    """The DEM's file name, as the client received or supplied it."""
    return Path(dem.path).name if dem.path else "the project's DEM"


def _terrain_page(project: Project, offered: int, result: TerrainResult, styles: dict[str, ParagraphStyle],
                  width: float) -> list:
    """The offered option over the DEM (SPEC §12): its figures, its terrain map with a legend, the assumptions."""
    scenario = project.scenarios[offered]
    required_m = float(scenario.required_sigma_z_m)
    f = result.figures
    number = client_numbers(project, offered)[offered]
    story: list = [Paragraph(_text(f"Accuracy over the terrain: {number}. {scenario.name}"), styles["title"]),
                   Paragraph(_text("σz at every cell of the DEM inside the block, from the offered option's flight "
                                   "lines and each line's height above the cell; the ground a line cannot see "
                                   "(shadow, layover) is masked."), styles["small"]), Spacer(1, 2 * mm)]
    rows = [
        ["DEM", _text(_dem_name(result.dem))],
        ["Grid", _text(_dem_grid(result.dem, result.sampled))],
        ["Cells in the block", f"{f.cells:,}"],
        ["Required σz (1σ)", f"{_metres(required_m)} m"],
        ["Mean σz over the visible cells (1σ)", f"{_metres(f.mean_sigma_z_m)} m"],
        ["LE90 over the visible cells", f"{_metres(f.le90_m)} m"],
        ["Block within the requirement", _share(f.share_within_requirement)],
        ["Shadow", _fraction(f.share_shadow)],
        ["Layover", _fraction(f.share_layover)],
        ["No usable stereo pair", _fraction(f.share_no_stereo)],
    ]
    table = Table([[Paragraph(_text(a), styles["body"]), Paragraph(b, styles["right"])] for a, b in rows],
                  colWidths=[70 * mm, 80 * mm], hAlign="LEFT")
    table.setStyle(_grid_style(header_rows=0))
    story.append(table)
    story.append(Paragraph("Shares of the block's ground over the DEM's cells: within the requirement rounded down to 0.1 %, "
                           "the others to the nearest 0.1 %.", styles["small"]))
    story.append(Spacer(1, 3 * mm))
    picture = terrain_picture(result, required_m, project.block.frame)
    pixels_w, pixels_h = image_size(picture.png)
    scale = min(MAP_MAX_WIDTH / pixels_w, MAP_MAX_HEIGHT / pixels_h)
    image = Image(io.BytesIO(picture.png), width=pixels_w * scale, height=pixels_h * scale)
    legend_width = width - MAP_MAX_WIDTH - 4 * mm
    side = Table([[image, _terrain_legend(picture.levels, required_m, styles, legend_width)]],
                 colWidths=[MAP_MAX_WIDTH + 4 * mm, legend_width], hAlign="LEFT")
    side.setStyle(TableStyle([("VALIGN", (0, 0), (-1, -1), "TOP"), ("LEFTPADDING", (0, 0), (-1, -1), 0),
                              ("RIGHTPADDING", (0, 0), (-1, -1), 0)]))
    story += [side, Spacer(1, 3 * mm)]
    notes = " ".join(f"{note}." if not note.endswith(".") else note for note in result.dem.notes)
    story.append(Paragraph(_text(TERRAIN_ASSUMPTIONS + (f" {notes}" if notes else "")), styles["small"]))
    return story


def _terrain_legend(levels: tuple[float, float], required_m: float, styles: dict[str, ParagraphStyle],
                    width: float) -> list:
    """The terrain map's key: the σz colours from ``levels`` with the requirement marked, the masks' colours."""
    body = _fonts()[0]
    low, high = levels
    steps = 48
    bar_w, bar_h, top = 9.0, 120.0, 8.0
    drawing = Drawing(width, bar_h + 2 * top)
    for index, colour in enumerate(sigma_legend(steps)):  # dark (low σz) at the bottom
        drawing.add(Rect(0, top + index * bar_h / steps, bar_w, bar_h / steps + 0.3, strokeColor=None,
                         fillColor=colors.HexColor("#" + colour)))
    high_y, low_y = top + bar_h - 3, top - 1
    drawing.add(String(bar_w + 3, high_y, f"{_metres(high)} m", fontName=body, fontSize=7.5))
    drawing.add(String(bar_w + 3, low_y, f"{_metres(low)} m", fontName=body, fontSize=7.5))
    if low <= required_m <= high:
        mark = top + (required_m - low) / (high - low) * bar_h
        drawing.add(Line(-2, mark, bar_w + 2, mark, strokeColor=FLAG, strokeWidth=1.2))
        label_y = min(max(mark - 2.5, low_y + 9), high_y - 9)  # clear of the end labels
        drawing.add(String(bar_w + 3, label_y, f"requirement {_metres(required_m)} m", fontName=body,
                           fontSize=7.5, fillColor=FLAG))
    masks = Table([["", Paragraph(_text(words), styles["small"])] for _colour, words in mask_legend()],
                  colWidths=[4 * mm, width - 6 * mm], hAlign="LEFT")
    mask_style = TableStyle([("VALIGN", (0, 0), (-1, -1), "TOP"), ("LEFTPADDING", (0, 0), (0, -1), 0),
                             ("LEFTPADDING", (1, 0), (1, -1), 2 * mm), ("TOPPADDING", (0, 0), (-1, -1), 1),
                             ("BOTTOMPADDING", (0, 0), (-1, -1), 1)])
    for row, (colour, _words) in enumerate(mask_legend()):
        mask_style.add("BACKGROUND", (0, row), (0, row), colors.HexColor("#" + colour))
    masks.setStyle(mask_style)
    return [Paragraph(_text("σz (m, 1σ) over a hillshade of the DEM"), styles["small"]), drawing,
            Spacer(1, 2 * mm), Paragraph(_text("Masked (no σz):"), styles["small"]), masks, Spacer(1, 2 * mm),
            Paragraph(_text("Red line: σz = the requirement; black: the flight lines; outside the block darkened; "
                            "the DEM's grid up, the arrow to true north, the bar to scale."), styles["small"])]


def _comparison_page(project: Project, evaluations: Sequence[Evaluation], offered: int,
                     styles: dict[str, ParagraphStyle], terrain: ProposalTerrain | None = None,
                     imagery: Sequence = ()) -> list:
    currency = _text(project.bid.currency)
    story: list = [Paragraph("The options compared", styles["title"]),
                   Paragraph("The options offered to the client, with the same bid inputs; the offered option is marked. "
                             + ("Grand total: each option's own price with tax on the project's block alone; the "
                                "job's price on page 1 flies each block's own scenario."
                                if _is_job(project) else "Grand total: the price with tax, as on page 1."),
                             styles["small"]), Spacer(1, 2 * mm)]
    rows = [["#", "Scenario", "Mean σz (m)", "LE90 (m)", "Within req. (block)", "Stereo (block)",
             "Rel. cost", f"Grand total ({currency})"]]
    numbers = client_numbers(project, offered)
    for index, number in numbers.items():
        scenario, evaluation = project.scenarios[index], evaluations[index]
        cost = scenario_bid(scenario, project.bid, project.block)
        block = block_result(scenario, evaluation, project.bid, project.block)
        rows.append([str(number), _option_name(index, offered, scenario, styles),
                     _metres(evaluation.mean_sigma_z_m), _metres(evaluation.le90_m),
                     _share(block.share_within_requirement), _share(block.stereo_share),
                     relative_cost_text(evaluation.relative_cost.total),
                     _money(client_price(cost, project.bid).grand_total)])
    # Satellite imagery offered beside the flights (SPEC §20): the price of the imagery page (`imagery_price`).
    for number, figure in enumerate(imagery, len(numbers) + 1):
        block = figure.block
        rows.append([str(number), Paragraph(_text(f"{figure.name} (satellite imagery)"), styles["small"]),
                     _metres(block["mean_sigma_z_m"]), _metres(block["le90_m"]),
                     _share(block["share_within_requirement"]), "—", "—",
                     "—" if figure.price is None else _money(figure.price.grand_total)])
    story.append(_options_table(rows, [8 * mm, 64 * mm, 16 * mm, 15 * mm, 18 * mm, 18 * mm, 14 * mm, 25 * mm],
                                numbers[offered] - 1, styles))
    if imagery:
        story.append(Paragraph("Satellite imagery options: σz over the block's sample points from the images' "
                               "intersection; the price is the imagery's, as on the imagery page (no flight).",
                               styles["small"]))
    if terrain is not None:
        story += _terrain_comparison(project, terrain, offered, styles)
    story += [Spacer(1, 4 * mm), Paragraph(_text(f"Written by the {APP_NAME}. Model: {CITATION}"), styles["small"])]
    return story


def _terrain_comparison(project: Project, terrain: ProposalTerrain, offered: int,
                        styles: dict[str, ParagraphStyle]) -> list:
    """Every option's figures over the DEM (SPEC §12), as the workbook's Scenarios sheet has them."""
    dem = terrain.offered.dem
    cells = terrain.figures[offered].cells
    rows = [["#", "Scenario", "Mean σz (m)", "LE90 (m)", "Within req.", "Shadow", "Layover", "No stereo"]]
    numbers = client_numbers(project, offered)
    for index, number in numbers.items():
        scenario, f = project.scenarios[index], terrain.figures[index]
        rows.append([str(number), _option_name(index, offered, scenario, styles), _metres(f.mean_sigma_z_m),
                     _metres(f.le90_m), _share(f.share_within_requirement), _fraction(f.share_shadow),
                     _fraction(f.share_layover), _fraction(f.share_no_stereo)])
    return [Paragraph("Over the terrain", styles["heading"]),
            Paragraph(_text(f"The same options at every cell of the block in {_dem_name(dem)} ({cells:,} cells); "
                            "mean σz and LE90 over the visible cells; masked cells fail the requirement."),
                      styles["small"]), Spacer(1, 1.5 * mm),
            _options_table(rows, [8 * mm, 58 * mm, 18 * mm, 16 * mm, 18 * mm, 20 * mm, 20 * mm, 20 * mm],
                           numbers[offered] - 1, styles)]


def client_numbers(project: Project, offered: int) -> dict[int, int]:
    """The options the client's proposal lists, in project order: scenario index (0-based) → the number the
    client reads (1, 2, …).  The scenarios marked ``offer_to_client`` "yes", and the offered one always; internal
    scenarios are left out and the others numbered without gaps."""
    listed = [i for i, s in enumerate(project.scenarios) if s.offer_to_client == "yes" or i == offered]
    return {index: number for number, index in enumerate(listed, 1)}


def _option_name(index: int, offered: int, scenario: Scenario, styles: dict[str, ParagraphStyle]) -> Paragraph:
    """A scenario's name for the comparison's rows, the offered one marked."""
    mark = "▶ " if index == offered and _fonts()[0] != "Helvetica" else ("> " if index == offered else "")
    return Paragraph(mark + _text(scenario.name), styles["small"])


def _options_table(rows: list[list], widths: list[float], offered: int, styles: dict[str, ParagraphStyle]) -> Table:
    """A comparison table: a header row, then one row per option, the one at position ``offered`` highlighted."""
    header = [Paragraph(_text(h), styles["bold"]) for h in rows[0]]
    table = Table([header] + rows[1:], colWidths=widths, repeatRows=1, hAlign="LEFT")
    style = _grid_style(right_from=2)
    style.add("BACKGROUND", (0, offered + 1), (-1, offered + 1), colors.HexColor("#FFF2CC"))
    style.add("FONTSIZE", (0, 1), (-1, -1), 7.5)
    table.setStyle(style)
    return table
