"""Images scenarios (``"mode": "images"``, SPEC §20) of a project: the block they are evaluated over.

The project file keeps them in `Project.images` (`image_entries`); this module gives what their figures
need from the project: the block's latitude, area and sample points.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.cost import BidInputs, LineItem
from ..core.image_scenario import ImagesScenario, point_result
from ..core.imagery_cost import imagery_line_items
from ..core.images_block import block_figures
from . import fileformat
from .client_price import MONEY_DECIMALS, quantity_decimals, rounded
from .image_entries import block_latitude_deg as entries_latitude
from .project import Project


def block_latitude_deg(project: Project) -> float | None:
    """Latitude of the located block's centroid, degrees; None for an unlocated block."""
    return entries_latitude(project.block)


def block_area_km2(project: Project) -> float:
    """The block's area, km²: the located polygon's, else L × B."""
    if project.block is not None:
        return float(project.block.frame.area_km2)
    return float(project.bid.block.area_km2)


def block_offsets(project: Project, per_axis: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Sample points of the block as (east, north) offsets from its centre, m: a midpoint grid.

    A located block: its polygon in the planning CRS (grid north taken as north: the UTM convergence is
    under 3° in a zone) and its centroid; an unlocated one: the L × B rectangle with L north–south.
    """
    if project.block is not None:
        shape = project.block.frame.polygon_en
        centre = shape.centroid
        min_x, min_y, max_x, max_y = shape.bounds
        xs = min_x + (np.arange(per_axis) + 0.5) * (max_x - min_x) / per_axis
        ys = min_y + (np.arange(per_axis) + 0.5) * (max_y - min_y) / per_axis
        grid_x, grid_y = np.meshgrid(xs, ys)
        import shapely  # here: an unlocated block never needs it (issue 24, item 14)

        inside = shapely.contains_xy(shape, grid_x, grid_y)
        return grid_x[inside] - centre.x, grid_y[inside] - centre.y
    block = project.bid.block
    east = (np.arange(per_axis) + 0.5) / per_axis * block.width_m - block.width_m / 2
    north = (np.arange(per_axis) + 0.5) / per_axis * block.length_m - block.length_m / 2
    grid_e, grid_n = np.meshgrid(east, north)
    return grid_e.ravel(), grid_n.ravel()


def load_with_images(path: Path) -> tuple[Project, list[tuple[int, ImagesScenario]]]:
    """The project and its images scenarios with their places (0-based) in the file's scenarios.

    Raises
    ------
    PlanError
        As `fileformat.load`; an images scenario's bad value is named as
        ``scenarios[K].images[I].field``.
    """
    project = fileformat.load(Path(path))
    return project, [(entry.place, entry.scenario) for entry in project.images]


def merge_in_place(flown: list[Any], images: list[tuple[int, Any]]) -> list[Any]:
    """The flown scenarios' entries with the images scenarios' put back at their places in the file."""
    merged = list(flown)
    for index, entry in images:
        merged.insert(index, entry)
    return merged


@dataclass(frozen=True)
class ImagesFigures:
    """What the workbook, the proposal and the app show of one images scenario (SPEC §20)."""

    place: int
    name: str
    point: dict[str, Any]
    """`image_scenario.point_result`: σz at the block's centre, the images and their pairs."""
    block: dict[str, float | int]
    """`images_block.block_figures` over the block's sample points."""
    imagery_items: tuple[LineItem, ...]
    """The imagery's line items over the block (empty: the scenario gives no prices)."""
    price: "ImageryPrice | None" = None
    """`imagery_price` of the items (None: no prices): what the proposal, the workbook and the app print."""

    @property
    def imagery_total(self) -> float | None:
        """The imagery's price with tax as printed (`ImageryPrice.grand_total`); None without prices."""
        return None if self.price is None else self.price.grand_total


@dataclass(frozen=True)
class ImageryPrice:
    """An images option's price as printed (SPEC §20 cost, §21 rounding): each item's quantity, rate and amount
    rounded as printed, the price their sum, the tax on it rounded, the grand total their sum."""

    items: tuple[tuple[LineItem, float, float, float], ...]
    """(item, quantity, rate, amount) as printed."""
    price: float
    tax_pct: float
    tax: float
    grand_total: float


def imagery_price(items: tuple[LineItem, ...], bid: BidInputs) -> ImageryPrice | None:
    """The one price of an images option (the proposal's imagery page and comparison, the workbook's Images
    sheet and Summary, the app): `client_price`'s rules — quantity and rate rounded as printed, amount =
    quantity × rate to cents, price = Σ amounts, tax = price × tax % to cents.  The imagery is the provider's
    quote: no contingency or margin.  None: no items."""
    if not items:
        return None
    printed = []
    for item in items:
        quantity = rounded(item.quantity, quantity_decimals(item.unit))
        rate = rounded(item.rate, MONEY_DECIMALS)
        printed.append((item, quantity, rate, rounded(quantity * rate, MONEY_DECIMALS)))
    price = rounded(sum(p[3] for p in printed), MONEY_DECIMALS)
    tax = rounded(price * bid.tax_pct / 100.0, MONEY_DECIMALS)
    return ImageryPrice(tuple(printed), price, float(bid.tax_pct), tax, rounded(price + tax, MONEY_DECIMALS))


def images_figures(project: Project) -> list[ImagesFigures]:
    """Each images scenario's figures over the project's block, in the file's order."""
    if not project.images:
        return []
    area = block_area_km2(project)
    east, north = block_offsets(project)
    figures = []
    for entry in project.images:
        scenario = entry.scenario
        items = imagery_line_items(scenario.imagery, area) if scenario.imagery is not None else ()
        figures.append(ImagesFigures(entry.place, scenario.name, point_result(scenario),
                                     block_figures(scenario, east, north), tuple(items),
                                     imagery_price(tuple(items), project.bid)))
    return figures


def image_description(image: dict[str, Any]) -> str:
    """One image in words: ``RADARSAT-1 F1 descending right: incidence 38.4°, look azimuth 280°, 6.25 m``."""
    label = f"{image['label']}: " if image.get("label") else ""
    pixel = f", {image['ground_pixel_m']:g} m pixels" if image.get("ground_pixel_m") else ""
    matching = f", matching {image['matching_px']:g} px" if image.get("matching_px") is not None else ""
    return (f"{label}incidence {image['incidence_deg']:.1f}°, look azimuth {image['look_azimuth_deg']:.0f}°"
            f"{pixel}{matching}")


def block_outline_en(project: Project) -> np.ndarray:
    """The block's outline as (east, north) offsets from its centre, m, closed: the located polygon in the
    planning CRS (grid north as north, as `block_offsets`), else the L × B rectangle with L north–south."""
    if project.block is not None:
        shape = project.block.frame.polygon_en
        centre = shape.centroid
        x, y = shape.exterior.coords.xy
        return np.column_stack([np.asarray(x) - centre.x, np.asarray(y) - centre.y])
    half_w, half_l = project.bid.block.width_m / 2, project.bid.block.length_m / 2
    return np.array([[-half_w, -half_l], [half_w, -half_l], [half_w, half_l], [-half_w, half_l], [-half_w, -half_l]])


def footprints_en(project: Project, entry: Any, catalogue: Any = None) -> list[tuple[str, np.ndarray]]:
    """Each image's footprint over the block, (label, closed ring of (east, north) offsets from its centre, m).

    An images scenario states its images at the block's centre, so each footprint is the beam's swath
    (its ground width W across the look, from the presets) centred there, as long along the track as the
    block's outline reaches: ``±W/2·a ± L·b`` with a the horizontal look direction (sin α, cos α) and b the
    track (cos α, −sin α).  Images without a published swath (stated one by one, or a beam whose preset has
    none) have no footprint.
    """
    from ..core.sensors import load_sensors

    data, scenario = entry.data, entry.scenario
    if "sensor" not in data:
        return []
    catalogue = catalogue or load_sensors()
    sensor = catalogue.sensor(str(data["sensor"]))
    reach = float(np.max(np.hypot(*block_outline_en(project).T))) * 1.2
    rings = []
    for image, beam_name in zip(scenario.images, data.get("beams") or []):
        swath = sensor.beam(beam_name).swath_m
        if swath is None:
            continue
        alpha = np.radians(image.look_azimuth_deg)
        look = np.array([np.sin(alpha), np.cos(alpha)])
        track = np.array([np.cos(alpha), -np.sin(alpha)])
        corners = [s * swath / 2 * look + t * reach * track for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))]
        rings.append((image.label, np.array(corners)))
    return rings
