"""A located block: the area of interest in WGS 84, its lines' heading and the planning CRS (file version 2).

`BlockFrame` puts the polygon in the planning CRS and in *block coordinates*: ``x`` across the lines (to the
right of the heading), ``y`` along them, both from the corner of the polygon's extent, so that the core's
unlocated L × B layout (`planner_gui.core.plan`) applies with L and B the polygon's extent along and across
the heading.

shapely (and pyproj, `geo.crs`) is imported where a block is made or framed, not with this module: a project
without a located block never needs them (issue 24, item 14).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.plan_error import PlanError
from .crs import centred_tm_crs, check_planning_crs, planning_crs, to_planning, to_wgs84, utm_crs_for

if TYPE_CHECKING:
    from shapely.geometry import Polygon

MAX_VERTICES = 20_000
Ring = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class LocatedBlock:
    """The block on the Earth: ``polygon`` (WGS 84 [longitude, latitude], outer ring, no closing point),
    ``holes`` (rings left out), ``heading_deg`` (grid bearing of the lines, clockwise from grid north) and
    ``crs`` (the planning CRS).  ``extra`` keeps keys this version does not know (``terrain`` …)."""

    polygon: Ring
    heading_deg: float
    crs: str
    holes: tuple[Ring, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {"polygon": [list(p) for p in self.polygon], "heading_deg": self.heading_deg,
                                "crs": self.crs}
        if self.holes:
            data["holes"] = [[list(p) for p in ring] for ring in self.holes]
        for key, value in self.extra.items():
            data.setdefault(key, value)
        return data

    @cached_property
    def frame(self) -> "BlockFrame":
        return BlockFrame(self)


def _ring(value: Any, where: str) -> Ring:
    if not isinstance(value, (list, tuple)):
        raise PlanError(where, type(value).__name__, "must be a list of [longitude, latitude] points")
    if len(value) > MAX_VERTICES:
        raise PlanError(where, f"{len(value)} points", f"has more than the {MAX_VERTICES:,} vertices the planner takes")
    points: list[tuple[float, float]] = []
    for index, point in enumerate(value):
        if (not isinstance(point, (list, tuple)) or len(point) < 2
                or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in point[:2])):
            raise PlanError(f"{where}[{index}]", point, "must be [longitude, latitude] in degrees")
        lon, lat = float(point[0]), float(point[1])
        if not (math.isfinite(lon) and math.isfinite(lat)) or not (-180 <= lon <= 180 and -90 <= lat <= 90):
            raise PlanError(f"{where}[{index}]", [lon, lat], "must be within ±180° longitude and ±90° latitude")
        points.append((lon, lat))
    if len(points) > 1 and points[0] == points[-1]:
        points.pop()
    if len(set(points)) < 3:
        raise PlanError(where, f"{len(set(points))} distinct points", "a polygon needs at least three distinct points")
    return tuple(points)


def make_block(polygon: Any, heading_deg: Any = None, crs: Any = None, holes: Any = (),
               extra: dict[str, Any] | None = None, where: str = "block") -> LocatedBlock:
    """A validated `LocatedBlock`; the CRS defaults to the UTM zone of the centroid and the heading to the
    long axis of the polygon's minimum rotated rectangle.

    Raises
    ------
    PlanError
        A ring that is not one (fewer than three points, outside ±180°/±90°, self-intersecting, too many
        vertices), a CRS that is not a projected one in metres, or a heading that is not a finite number.
    """
    ring = _ring(polygon, f"{where}.polygon")
    hole_rings = tuple(_ring(h, f"{where}.holes[{i}]") for i, h in enumerate(holes or ()))
    if crs is None:
        # Longitudes unwrapped from the first vertex: a ring across the antimeridian (179.8° … −179.8°) has
        # its centroid at 180°, not at 0°, half the world away.
        lon = np.array([p[0] for p in ring])
        lon = lon[0] + (lon - lon[0] + 180.0) % 360.0 - 180.0
        from shapely.geometry import Polygon

        centroid = Polygon(zip(lon, [p[1] for p in ring])).centroid
        crs = default_crs(ring, (centroid.x + 180.0) % 360.0 - 180.0, centroid.y)
    if not isinstance(crs, str):
        raise PlanError(f"{where}.crs", crs, "must be text such as \"EPSG:32610\"")
    try:
        planning_crs(crs)
    except PlanError as error:
        raise error.within(where) from None
    shape = _planning_polygon(ring, hole_rings, crs)
    if not shape.is_valid:
        raise PlanError(f"{where}.polygon", f"{len(ring)} points",
                        f"is not a simple polygon: {_invalid_words(shape, crs)}")
    if shape.area <= 0:
        raise PlanError(f"{where}.polygon", f"{len(ring)} points", "encloses no area")
    try:  # SPEC §18: a CRS that would distort the block is refused, naming the error
        check_planning_crs(crs, [p[0] for p in ring], [p[1] for p in ring])
    except PlanError as error:
        raise error.within(where) from None
    if heading_deg is None:
        heading_deg = long_axis_bearing(shape)
    if isinstance(heading_deg, bool) or not isinstance(heading_deg, (int, float)) or not math.isfinite(heading_deg):
        raise PlanError(f"{where}.heading_deg", heading_deg, "must be a bearing in degrees, clockwise from grid north")
    return LocatedBlock(ring, float(heading_deg) % 360.0, crs, hole_rings, dict(extra or {}))


def _invalid_words(shape, crs: str) -> str:
    """GEOS's reason (``Self-intersection[746018.76 4052919.65]``) with its place as latitude and longitude, as
    a GIS user finds it on a map, not in the planning CRS's metres."""
    import re

    from shapely.validation import explain_validity

    reason = explain_validity(shape)
    found = re.fullmatch(r"(.*)\[([-+\d.eE]+) ([-+\d.eE]+)\]", reason)
    if found is None:
        return reason
    lon, lat = to_wgs84(crs, float(found.group(2)), float(found.group(3)))
    return f"{found.group(1).lower()} near {float(lat):.5f}°, {float(lon):.5f}° (latitude, longitude)"


def default_crs(ring: Ring, longitude: float, latitude: float) -> str:
    """The UTM zone of the centroid (``longitude``, ``latitude``), or a transverse Mercator centred there when
    the zone's area of use does not hold the ring (a block across a zone's edge)."""
    utm = utm_crs_for(longitude, latitude)
    try:
        check_planning_crs(utm, [p[0] for p in ring], [p[1] for p in ring])
    except PlanError:
        return centred_tm_crs(longitude, latitude)
    return utm


def _planning_polygon(ring: Ring, holes: tuple[Ring, ...], crs: str) -> Polygon:
    from shapely.geometry import Polygon

    def project(points: Ring) -> list[tuple[float, float]]:
        lon, lat = np.array(points).T
        e, n = to_planning(crs, lon, lat)
        return list(zip(np.atleast_1d(e).tolist(), np.atleast_1d(n).tolist()))

    return Polygon(project(ring), [project(h) for h in holes])


def long_axis_bearing(shape: Polygon) -> float:
    """Grid bearing (0–180°, clockwise from grid north) of the long side of the minimum rotated rectangle."""
    rectangle = shape.minimum_rotated_rectangle
    corners = np.array(rectangle.exterior.coords)[:4]
    sides = np.diff(np.vstack([corners, corners[:1]]), axis=0)
    longest = sides[np.argmax(np.hypot(sides[:, 0], sides[:, 1]))]
    return math.degrees(math.atan2(longest[0], longest[1])) % 180.0


class BlockFrame:
    """The polygon in the planning CRS and in block coordinates (x across, y along the heading, metres)."""

    def __init__(self, block: LocatedBlock) -> None:
        import shapely.affinity

        self.block = block
        self.crs = block.crs
        self.polygon_en = _planning_polygon(block.polygon, block.holes, block.crs)
        theta = math.radians(block.heading_deg)
        self._cos, self._sin = math.cos(theta), math.sin(theta)
        rotated = shapely.affinity.affine_transform(self.polygon_en, [self._cos, -self._sin, self._sin, self._cos, 0, 0])
        min_x, min_y, max_x, max_y = rotated.bounds
        self._offset = (min_x, min_y)
        self.polygon_block = shapely.affinity.translate(rotated, -min_x, -min_y)
        self.width_m = max_x - min_x
        self.length_m = max_y - min_y

    @property
    def area_km2(self) -> float:
        return self.polygon_en.area / 1e6

    def to_en(self, x, y):
        """Block coordinates to easting/northing (m) in the planning CRS."""
        x = np.asarray(x, dtype=float) + self._offset[0]
        y = np.asarray(y, dtype=float) + self._offset[1]
        return x * self._cos + y * self._sin, -x * self._sin + y * self._cos

    def to_block(self, easting, northing):
        """Easting/northing (m) to block coordinates."""
        e, n = np.asarray(easting, dtype=float), np.asarray(northing, dtype=float)
        return e * self._cos - n * self._sin - self._offset[0], e * self._sin + n * self._cos - self._offset[1]

    def to_lonlat(self, x, y):
        """Block coordinates to WGS 84 longitude/latitude (degrees)."""
        return to_wgs84(self.crs, *self.to_en(x, y))

    def block_to_en_geometry(self, geometry):
        """A shapely geometry in block coordinates, in the planning CRS."""
        import shapely.affinity

        ox, oy = self._offset
        c, s = self._cos, self._sin
        # E = (x + ox)·c + (y + oy)·s ; N = −(x + ox)·s + (y + oy)·c
        return shapely.affinity.affine_transform(geometry, [c, s, -s, c, ox * c + oy * s, -ox * s + oy * c])
