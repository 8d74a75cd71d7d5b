"""Every field's metadata, declared once: the scenario's and the bid's.

Validation (`scenario.validate`, `project.validate_bid`), unit parsing
(`units`), the table's columns (`table`), the workbook's columns and the Help
read these tables; which viewing modes a scenario field applies to is the
mode's decision (`planner_gui.core.modes`), asked through `applies`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core.geometry import COMBINATIONS, LOOKS, MODES, REDUCTIONS, StereoGeometry
from ..core.images import EARTHS

OFFER_CHOICES = ("yes", "no")
"""A scenario's ``offer_to_client``: listed in the client's proposal, or internal."""
from ..core.modes import REGISTRY, ViewingMode, viewing_mode
from ..core.plan_error import PlanError

MAX_LENGTH_M = 10_000_000.0  # 10 000 km: larger is a typing slip, and overflows nothing


@dataclass(frozen=True)
class FieldSpec:
    """One field: its file name, what a person reads, its unit, kind and limits.

    ``kind`` is ``text``, ``paragraphs`` (text of several lines), ``choice``,
    ``length``, ``angle``, ``count``, ``speed``, ``minutes``, ``hours``,
    ``days``, ``money``, ``percent`` or ``share`` (a fraction 0–1): it says how
    typing is parsed and how a number is shown.  ``minimum``/``maximum`` are
    the field's own limits (rules between fields live in the validation and
    in the modes); ``above_minimum`` makes the minimum exclusive.
    """

    name: str
    label: str
    unit: str
    kind: str
    help: str
    rule: str = ""
    minimum: float | None = None
    maximum: float | None = None
    above_minimum: bool = False
    optional: bool = False
    choices: tuple[str, ...] = ()

    @property
    def title(self) -> str:
        """The label with its unit, as a column header: ``Altitude (m)``."""
        return f"{self.label} ({self.unit})" if self.unit else self.label

    def describe(self) -> str:
        """Meaning, unit and rule in one or two sentences (tooltips, the Help)."""
        unit = f" In {self.unit}." if self.unit and self.kind not in ("count", "money") else ""
        rule = f" Rule: {self.rule}." if self.rule else ""
        return f"{self.help}.{unit}{rule}"


SCENARIO_FIELDS: tuple[FieldSpec, ...] = (
    FieldSpec("name", "Name", "", "text", "What the scenario is, shown in the table and the bid",
              "one line, not empty"),
    FieldSpec("mode", "Mode", "", "choice", "How the lines are flown: parallel, or two sets crossing at right angles",
              choices=MODES),
    FieldSpec("look", "Look", "", "choice",
              "Parallel lines: same-side (all look the same way) or opposite-side (two lines face each other)",
              choices=LOOKS),
    FieldSpec("altitude_m", "Altitude", "m", "length", "Flight altitude; h = altitude − terrain",
              "at least 10 m above the terrain"),
    FieldSpec("altitude2_m", "Altitude 2", "m", "length",
              "The farther line's altitude (the paper's two-altitude mode); empty for one altitude",
              "empty, or at least 10 m above the terrain", optional=True),
    FieldSpec("terrain_m", "Terrain", "m", "length", "Terrain height under the block"),
    FieldSpec("near_range_m", "Near range", "m", "length", "Ground range from a line's track to its swath's near edge",
              "0 or more", minimum=0.0),
    FieldSpec("swath_m", "Swath", "m", "length", "Ground swath width W", "at least 100 m", minimum=100.0),
    FieldSpec("spacing_m", "Spacing", "m", "length", "d, between adjacent lines",
              "0 (two altitudes stacked over one track) or at least 10 m; same side (n − 1)·d < W; "
              "opposite side: the facing swaths overlap; right angle 0 < d ≤ W", minimum=0.0),
    FieldSpec("coverage", "Coverage", "lines", "count", "n, the lines that see each point (same side)",
              "a whole number from 2 to 20", minimum=2, maximum=20),
    FieldSpec("reduction", "Reduction", "", "choice",
              "Same side: all (every pair combined by inverse variance) or best-pair (the widest pair only)",
              choices=REDUCTIONS),
    FieldSpec("sigma_range_m", "σ range", "m", "length", "Slant-range error σR, 1σ", "0 or more", minimum=0.0),
    FieldSpec("sigma_across_m", "σ across", "m", "length", "Navigation error across the line, 1σ",
              "0 or more", minimum=0.0),
    FieldSpec("sigma_vertical_m", "σ vertical", "m", "length", "Navigation error in altitude, 1σ",
              "0 or more", minimum=0.0),
    FieldSpec("sigma_ortho_deg", "σ ortho", "°", "angle", "Orthogonality error σψ of the crossing sets, 1σ",
              "0 to 45°", minimum=0.0, maximum=45.0),
    FieldSpec("required_sigma_z_m", "Required σz", "m", "length", "The client's 1σ elevation accuracy",
              "greater than 0", minimum=0.0, above_minimum=True),
    FieldSpec("combination", "Combination", "", "choice",
              "Same side: rigorous (the default: every image intersected at once by least squares) or paper "
              "(Graham's pairs combined as if independent, Table 2 — optimistic for n ≥ 3); chooses the "
              "figures of the region, the block and the requirement",
              choices=COMBINATIONS),
    FieldSpec("requirement_source", "Requirement source", "", "text",
              "The standard the requirement came from, as the bid states it (\"NMAS, 20 m contour interval\", "
              "\"LE90 10 m\"); empty: a plain 1σ σz", "one line of at most 200 characters, or empty",
              optional=True),
    FieldSpec("offer_to_client", "Offer to client", "", "choice",
              "yes: the client's proposal lists this option among the options compared; no: an internal "
              "scenario, kept out of the client's PDF (the workbook keeps every scenario)", choices=OFFER_CHOICES),
    FieldSpec("earth", "Earth", "", "choice",
              "Parallel lines: flat (the paper's plane, the default) or sphere (each ray's true length and direction "
              "over a sphere of the Gaussian mean radius at the located block's latitude, 45° unlocated: the drop is "
              "166 m at 46 km; SPEC §16, §20)",
              choices=EARTHS),
)
SCENARIO_FIELD: dict[str, FieldSpec] = {f.name: f for f in SCENARIO_FIELDS}

BID_FIELDS_SPEC: tuple[FieldSpec, ...] = (
    FieldSpec("block_length_m", "Block length (along the lines)", "m", "length",
              "The block's extent along the flight lines, L", minimum=1.0, maximum=10_000_000.0),
    FieldSpec("block_width_m", "Block width (across the lines)", "m", "length",
              "The block's extent across the flight lines, B", minimum=1.0, maximum=10_000_000.0),
    FieldSpec("run_in_m", "Run-in + run-out per line", "m", "length",
              "Distance flown on line before and after the block", minimum=0.0, maximum=1_000_000.0),
    FieldSpec("ground_speed_kmh", "Ground speed", "km/h", "speed", "Speed over the ground on line",
              minimum=1.0, maximum=5_000.0),
    FieldSpec("turn_time_min", "Turn time per line", "min", "minutes", "Time to turn onto the next line",
              minimum=0.0, maximum=10_000.0),
    FieldSpec("transit_time_h", "Transit (ferry) time", "h", "hours", "Ferry to and from the block",
              minimum=0.0, maximum=10_000.0),
    FieldSpec("hourly_rate", "Aircraft hourly rate", "money/h", "money", "Aircraft and crew per flight hour",
              minimum=0.0, maximum=1e9),
    FieldSpec("mobilisation", "Mobilisation", "money", "money", "Bringing the aircraft and crew to the project",
              minimum=0.0, maximum=1e12),
    FieldSpec("reduction_rate_per_km2", "Data reduction rate per km² per stereo model", "money/km²", "money",
              "Reducing one stereo model of one km²", minimum=0.0, maximum=1e9),
    FieldSpec("contingency_pct", "Contingency", "%", "percent", "A share of collection and reduction",
              minimum=0.0, maximum=100.0),
    FieldSpec("demobilisation", "Demobilisation", "money", "money", "Taking the aircraft and crew home after the project",
              minimum=0.0, maximum=1e12),
    FieldSpec("crew_people", "Crew on per diem", "people", "count", "People paid a per diem while on the project",
              minimum=0.0, maximum=1_000.0),
    FieldSpec("crew_days", "Crew days", "days", "days", "Days each of them is on the project",
              minimum=0.0, maximum=10_000.0),
    FieldSpec("per_diem", "Per diem", "money/person/day", "money", "Living costs of one person for one day",
              minimum=0.0, maximum=1e9),
    FieldSpec("standby_days", "Standby / weather days", "days", "days", "Days waiting for weather or permission",
              minimum=0.0, maximum=10_000.0),
    FieldSpec("standby_day_rate", "Standby day rate", "money/day", "money", "Aircraft and crew standing by, per day",
              minimum=0.0, maximum=1e9),
    FieldSpec("qa_pm_pct", "QA / project management", "%", "percent",
              "A share of every other line item, for quality assurance and project management",
              minimum=0.0, maximum=100.0),
    FieldSpec("margin_pct", "Margin", "%", "percent", "Added to subtotal + contingency: the price",
              minimum=0.0, maximum=1_000.0),
    FieldSpec("tax_pct", "Tax", "%", "percent", "Sales tax or VAT on the price", minimum=0.0, maximum=100.0),
    FieldSpec("currency", "Currency", "", "text", "The money unit shown with every figure", "up to 12 characters"),
    FieldSpec("client", "Client", "", "text", "Who the bid is for", "one line", optional=True),
    FieldSpec("project_reference", "Project reference", "", "text", "The client's or the tender's reference",
              "one line", optional=True),
    FieldSpec("revision", "Revision", "", "text", "The bid's revision, such as A or 2", "one line", optional=True),
    FieldSpec("date", "Date", "", "text", "The bid's date, such as 2026-12-15", "one line", optional=True),
    FieldSpec("validity", "Valid for", "", "text", "How long the price holds, such as 90 days", "one line",
              optional=True),
    FieldSpec("prepared_by", "Prepared by", "", "text", "Who wrote the bid", "one line", optional=True),
    FieldSpec("selected_scenario", "Offered option", "", "text",
              "The name of the scenario offered; empty: the cheapest that meets the requirement over the block",
              "empty or a scenario's name", optional=True),
    FieldSpec("assumptions", "Assumptions", "", "paragraphs", "What the price assumes, one per line",
              "text of up to 4000 characters", optional=True),
    FieldSpec("exclusions", "Exclusions", "", "paragraphs", "What the price does not include, one per line",
              "text of up to 4000 characters", optional=True),
    # Page 1 of the proposal (SPEC §21); empty: the proposal's own wording.
    FieldSpec("scope", "Scope", "", "paragraphs", "The work offered, in the client's words; empty: the proposal "
              "describes the block and the plan", "text of up to 4000 characters", optional=True),
    FieldSpec("deliverables", "Deliverables", "", "paragraphs", "What the client receives, one per line; empty: "
              "the proposal's standard list", "text of up to 4000 characters", optional=True),
    FieldSpec("payment_terms", "Payment terms", "", "paragraphs", "When and how the price is paid, such as 30 % "
              "on signature, 70 % on delivery", "text of up to 4000 characters", optional=True),
)
TEXT_KINDS = ("text", "paragraphs")
MAX_PARAGRAPHS_LENGTH = 4000
BID_FIELD: dict[str, FieldSpec] = {f.name: f for f in BID_FIELDS_SPEC}


def applies(field: str, mode: ViewingMode) -> bool:
    """True when scenario ``field`` means something in ``mode`` (the mode decides)."""
    return mode.applies(field)


def applicable_modes(field: str) -> tuple[ViewingMode, ...]:
    """The registered modes ``field`` applies to (for the Help and the README)."""
    return tuple(m for m in REGISTRY if m.applies(field))


def field_applies(field: str, geometry: StereoGeometry) -> bool:
    """True when ``field`` applies to the scenario's mode (False if it has none)."""
    try:
        return viewing_mode(geometry).applies(field)
    except PlanError:
        return True


# The job of SPEC §17 (file version 3, ``project.job``): one table per object of the file.
LOOK_SIDES = ("both", "left", "right")
JOB_BASE_FIELDS: tuple[FieldSpec, ...] = (
    FieldSpec("name", "Base", "", "text", "The airport the sorties fly from", "one line, not empty"),
    FieldSpec("lon", "Longitude", "°", "angle", "The base's WGS 84 longitude", "−180 to 180",
              minimum=-180.0, maximum=180.0),
    FieldSpec("lat", "Latitude", "°", "angle", "The base's WGS 84 latitude", "−90 to 90", minimum=-90.0, maximum=90.0),
)
JOB_AIRCRAFT_FIELDS: tuple[FieldSpec, ...] = (
    FieldSpec("name", "Aircraft", "", "text", "The aircraft flown", "one line, not empty"),
    FieldSpec("true_airspeed_kmh", "True airspeed", "km/h", "speed", "Speed through the air on line and in turns",
              "greater than 0", minimum=0.0, maximum=5_000.0, above_minimum=True),
    FieldSpec("ferry_speed_kmh", "Ferry speed", "km/h", "speed", "Speed on the ferry to, between and from the blocks",
              "greater than 0", minimum=0.0, maximum=5_000.0, above_minimum=True),
    FieldSpec("endurance_h", "Endurance", "h", "hours", "Hours the aircraft can fly on a full load of fuel",
              "greater than the reserve", minimum=0.0, maximum=100.0, above_minimum=True),
    FieldSpec("reserve_h", "Reserve", "h", "hours", "Fuel kept for the landing, in hours of flight",
              "0 or more, less than the endurance", minimum=0.0, maximum=100.0),
    FieldSpec("bank_deg", "Bank angle", "°", "angle", "Bank in turns: r = V²/(g·tan φ)",
              "more than 0°, at most 60°", minimum=0.0, maximum=60.0, above_minimum=True),
    FieldSpec("look_sides", "Look sides", "", "choice",
              "Sides the antenna can look to: both, or only left or right of the direction of flight",
              choices=LOOK_SIDES),
    FieldSpec("hourly_rate", "Hourly rate", "money/h", "money", "Aircraft and crew per flight hour",
              minimum=0.0, maximum=1e9),
    FieldSpec("ceiling_m", "Ceiling", "m", "length", "The highest altitude the aircraft flies",
              "at least every block's scenario altitude", minimum=0.0, maximum=100_000.0, above_minimum=True),
)
JOB_DAY_FIELDS: tuple[FieldSpec, ...] = (
    FieldSpec("sorties_per_day", "Sorties per day", "", "count", "Most sorties flown in one day",
              "a whole number from 1 to 24", minimum=1.0, maximum=24.0),
    FieldSpec("max_flight_h_per_day", "Flight hours per day", "h", "hours", "Most hours flown in one day",
              "more than 0, at most 24", minimum=0.0, maximum=24.0, above_minimum=True),
    FieldSpec("flyable_share", "Flyable share of days", "", "share",
              "The share of days on site with flying weather, as a fraction", "more than 0, at most 1",
              minimum=0.0, maximum=1.0, above_minimum=True),
    FieldSpec("mobilisation_days", "Mobilisation days", "days", "days", "Days to bring the crew and go home",
              "0 or more", minimum=0.0, maximum=10_000.0),
)
JOB_WIND_FIELDS: tuple[FieldSpec, ...] = (
    FieldSpec("from_deg", "Wind from", "°", "angle", "The direction the wind blows from, true", "0 to 360",
              minimum=0.0, maximum=360.0),
    FieldSpec("speed_kmh", "Wind speed", "km/h", "speed", "The wind's speed", "0 or more, less than the true airspeed",
              minimum=0.0, maximum=1_000.0),
)


# An images scenario (``"mode": "images"``, SPEC §20) and each of its images: the app's editor, the Help and
# the docs read these; the numbers' limits are `core.image_scenario.LIMITS` (the validation's own).
def _images_field(name: str, label: str, unit: str, kind: str, help: str, **more) -> FieldSpec:
    from ..core.image_scenario import LIMITS

    if name in LIMITS:
        low, high, above = LIMITS[name]
        sign = "more than" if above else "from"
        return FieldSpec(name, label, unit, kind, help, f"{sign} {low:g} to {high:g}", minimum=low, maximum=high,
                         above_minimum=above, **more)
    return FieldSpec(name, label, unit, kind, help, **more)


IMAGES_SCENARIO_FIELDS: tuple[FieldSpec, ...] = (
    _images_field("name", "Name", "", "text", "What the scenario is, shown in the table and the bid"),
    _images_field("mode", "Mode", "", "choice", "images: a scenario of images stated at the block",
                  choices=("images",)),
    _images_field("earth", "Earth", "", "choice", "The Earth the images are intersected on: a sphere of the "
                  "Gaussian mean radius at the block's latitude (the default), or flat", choices=EARTHS),
    _images_field("altitude_m", "Altitude", "m", "length", "The sensor's height above the Earth; empty: angles "
                  "only (the preset's, for a sensor)", optional=True),
    _images_field("latitude_deg", "Latitude", "°", "angle", "Where the block is; empty: the located block's",
                  optional=True),
    _images_field("images", "Images", "", "list", "The images one by one (incidence or off-nadir, look azimuth, "
                  "pixel, matching); or give a sensor, beams and passes", optional=True),
    _images_field("sensor", "Sensor", "", "choice", "A sensor preset (resources/sensors/sensors.json)",
                  optional=True),
    _images_field("beams", "Beams", "", "list", "One beam of the sensor per image", optional=True),
    _images_field("passes", "Passes", "", "list", "ascending or descending, one per beam", optional=True),
    _images_field("look_sides", "Look sides", "", "list", "right or left, one per beam; empty: the sensor's first",
                  optional=True),
    _images_field("ground_pixel_m", "Ground pixel", "m", "length", "Ground pixel spacing of every image; empty: "
                  "each image's or beam's", optional=True),
    _images_field("matching_px", "Matching", "px", "length", "Matching precision of a pair in pixels; empty: the "
                  "default for how the pair's looks differ (docs/satellites.md)", optional=True),
    _images_field("sigma_range_m", "σ range", "m", "length", "1σ slant-range error of every image", optional=True),
    _images_field("sigma_across_m", "σ across", "m", "length", "1σ across-track position error of the sensor",
                  optional=True),
    _images_field("sigma_vertical_m", "σ vertical", "m", "length", "1σ vertical position error of the sensor",
                  optional=True),
    _images_field("sigma_along_m", "σ along", "m", "length", "1σ along-track position or timing error",
                  optional=True),
    _images_field("required_sigma_z_m", "Required σz", "m", "length", "The accuracy the scenario must meet"),
    _images_field("requirement_source", "Requirement source", "", "text", "Where the requirement comes from",
                  optional=True),
    _images_field("combination", "Combination", "", "choice", "How the images combine: rigorous (least squares "
                  "of all of them, the default) or paper (Graham's pairs by inverse variance, optimistic for three "
                  "or more)", choices=COMBINATIONS, optional=True),
    _images_field("reduction", "Reduction", "", "choice", "all: every image; best-pair: the best pair of them",
                  choices=REDUCTIONS, optional=True),
    _images_field("imagery", "Imagery prices", "", "object", "The provider's quote: price per km² archive and new "
                  "tasking, minimum order, processing per image, tasking per image", optional=True),
)
IMAGE_FIELDS: tuple[FieldSpec, ...] = (
    _images_field("incidence_deg", "Incidence", "°", "angle", "Angle at the block between the vertical and the "
                  "ray to the sensor (or give the off-nadir angle)", optional=True),
    _images_field("off_nadir_deg", "Off-nadir", "°", "angle", "Angle at the sensor between its nadir and the ray",
                  optional=True),
    _images_field("look_azimuth_deg", "Look azimuth", "°", "angle", "Bearing, from north, of the horizontal "
                  "direction from the sensor to the block"),
    _images_field("ground_pixel_m", "Ground pixel", "m", "length", "The image's ground pixel spacing", optional=True),
    _images_field("matching_px", "Matching", "px", "length", "The image's pair matching precision in pixels; "
                  "empty: the default", optional=True),
    _images_field("label", "Label", "", "text", "What the image is, for reports", optional=True),
    *(_images_field(name, label, "m", "length", help, optional=True) for name, label, help in (
        ("sigma_range_m", "σ range", "1σ slant-range error of the image"),
        ("sigma_across_m", "σ across", "1σ across-track position error of its sensor"),
        ("sigma_vertical_m", "σ vertical", "1σ vertical position error of its sensor"),
        ("sigma_along_m", "σ along", "1σ along-track position or timing error"))),
)

# The search's bounds (`planner_gui.search.bounds.SearchBounds`): the dialog's labels and the words of its
# refusals, one place (issue 24 item 12: a refusal named the field ``altitude_max_m``).
SEARCH_FIELDS: tuple[FieldSpec, ...] = (
    FieldSpec("modes", "Modes", "", "choice", "The viewing modes the search may try"),
    FieldSpec("required_sigma_z_m", "Required σz (1σ)", "m", "length", "What a plan must reach"),
    FieldSpec("within", "Share of the block within it", "%", "percent",
              "The share of the block that must meet the requirement"),
    FieldSpec("altitude_min_m", "Lowest altitude", "m", "length", "The lowest altitude tried",
              "at least 10 m above the terrain"),
    FieldSpec("altitude_max_m", "Highest altitude", "m", "length", "The highest altitude tried",
              "at least the lowest altitude"),
    FieldSpec("altitude_step_m", "Altitude step", "m", "length", "The step between the altitudes tried",
              "more than 0, at most 400 altitudes"),
    FieldSpec("max_coverage", "Largest coverage n", "", "count", "The most lines imaging a point"),
    FieldSpec("min_depression_deg", "Smallest depression angle at far range", "°", "angle",
              "Altitudes whose far edge is seen at a shallower angle are left out", "0 to less than 90°"),
)
SEARCH_FIELD: dict[str, FieldSpec] = {f.name: f for f in SEARCH_FIELDS}
