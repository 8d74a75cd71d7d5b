"""Coordinate reference systems: the planning CRS and transformations (pyproj, offline database).

pyproj is imported by the functions that use it, not with this module: a command on a project without a
located block never needs PROJ, and importing it is most of the command line's start (issue 24, item 14).
"""

from __future__ import annotations

import re
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pyproj import CRS, Transformer

from ..core.plan_error import PlanError

WGS84 = "EPSG:4326"
# What in a PROJ string, WKT or PROJJSON names a file PROJ would open: grids, init files, a transformation's
# parameter file.  Such a file could be a FIFO (PROJ then waits for ever) or anything on the disk.
_FILE_REFERENCE = re.compile(r"""(?ix) (?:\+|\b)(?P<key>nadgrids|geoidgrids|grids|init|file)\s*=\s*(?P<value>[^\s"\]]*)
                                 | PARAMETERFILE\s*\[\s*"[^"]*"\s*,\s*"(?P<file>[^"]*)"
                                 | "(?:parameter_file|file)"\s*:""")
_NO_GRID = ("@null", "null", "")
_DATABASE_INIT = re.compile(r"(?i)(epsg|esri|iau_2015|ignf|nkg|ogc):\w+")


def refuse_file_references(text: str, where: str) -> None:
    """Refuse a CRS text that names a file (``+nadgrids=/tmp/x``, ``init=./mine:1``, a WKT ``PARAMETERFILE``);
    ``@null`` grids and ``init=epsg:…`` (answered by PROJ's own database) are allowed.

    Raises
    ------
    PlanError
        Naming ``where`` and what names the file.
    """
    for match in _FILE_REFERENCE.finditer(text):
        key, value = (match.group("key") or "").lower(), match.group("value") or ""
        if key in ("nadgrids", "geoidgrids", "grids") and all(v.lstrip("@") in _NO_GRID
                                                             for v in value.split(",")):
            continue
        if key == "init" and _DATABASE_INIT.fullmatch(value):
            continue
        named = match.group(0).strip()[:60]
        raise PlanError("", where, f"{where}: the coordinate reference system names a file ({named}): the "
                                   "planner does not let PROJ open files a CRS names (grids, init files); "
                                   "give the CRS as an EPSG code or a WKT without them")


def user_crs(text: str, where: str) -> CRS:
    """A CRS from a file's text (a GeoJSON ``crs`` name, a ``.prj``) after `refuse_file_references`.

    Raises
    ------
    PlanError
        It names a file, or pyproj cannot read it.
    """
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    refuse_file_references(text, where)
    try:
        return CRS.from_user_input(text)
    except CRSError as error:
        raise PlanError("", where, f"{where}: cannot be read as a coordinate reference system ({error})") \
            from None


def centred_tm_crs(longitude: float, latitude: float) -> str:
    """A transverse Mercator centred on a meridian through the point, scaled as UTM (k0 = 0.9996), WGS 84: the
    planning CRS of a block that its UTM zone's area of use does not hold (across a zone's edge)."""
    false_northing = 0 if latitude >= 0 else 10_000_000
    return (f"+proj=tmerc +lat_0=0 +lon_0={round(longitude, 3):g} +k=0.9996 +x_0=500000 +y_0={false_northing} "
            "+datum=WGS84 +units=m +no_defs +type=crs")


def utm_crs_for(longitude: float, latitude: float) -> str:
    """The WGS 84 UTM zone of a point, as ``EPSG:326zz`` (north) or ``EPSG:327zz`` (south)."""
    zone = min(int((longitude + 180.0) // 6.0) + 1, 60)
    return f"EPSG:{32600 + zone if latitude >= 0 else 32700 + zone}"


@lru_cache(maxsize=64)
def planning_crs(text: str) -> CRS:
    """A projected CRS in metres from its name (``EPSG:32610``, WKT, PROJ string).

    Raises
    ------
    PlanError
        The text is no CRS pyproj knows, or not a projected CRS in metres.
    """
    try:
        refuse_file_references(text, "crs")
    except PlanError as error:
        raise PlanError("crs", text, error.rule.removeprefix("crs: ")) from None
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        crs = CRS.from_user_input(text)
    except CRSError as error:
        raise PlanError("crs", text, f"is not a coordinate reference system the planner knows ({error})") from None
    if not crs.is_projected:
        raise PlanError("crs", text, "must be a projected CRS in metres (for example a UTM zone, EPSG:32610)")
    unit = crs.axis_info[0].unit_name if crs.axis_info else ""
    if unit not in ("metre", "meter"):
        raise PlanError("crs", text, f"must have its axes in metres, not {unit or 'no unit'}")
    return crs


@lru_cache(maxsize=128)
def parsed_crs(text: str) -> CRS:
    """The pyproj CRS of ``text`` (``EPSG:32610``, WKT…), built once per text: parsing a WKT costs ~20 ms.

    Raises
    ------
    pyproj.exceptions.CRSError
        The text is no CRS.
    """
    from pyproj import CRS

    return CRS.from_user_input(text)


@lru_cache(maxsize=256)
def same_crs(a: str, b: str) -> bool:
    """Whether two CRS texts name one CRS (axis order aside: every transformation here is x-y)."""
    return a == b or parsed_crs(a).equals(parsed_crs(b), ignore_axis_order=True)


@lru_cache(maxsize=64)
def transformer(source: str, target: str) -> Transformer:
    """A cached always-x-y (longitude, latitude first) transformer between two CRS."""
    from pyproj import Transformer

    return Transformer.from_crs(parsed_crs(source), parsed_crs(target), always_xy=True)


def to_planning(crs: str, longitude, latitude):
    """WGS 84 longitude/latitude (degrees) to easting/northing (m) in ``crs``."""
    return transformer(WGS84, crs).transform(longitude, latitude)


def to_wgs84(crs: str, easting, northing):
    """Easting/northing (m) in ``crs`` to WGS 84 longitude/latitude (degrees)."""
    return transformer(crs, WGS84).transform(easting, northing)


MAX_SCALE_ERROR = 0.001
"""The largest |k − 1| over the block a planning CRS may have (0.1 %: lengths and areas true to it)."""
MAX_ANGULAR_DISTORTION_DEG = 1e-4
"""A conformal CRS keeps angles: its angular distortion (PROJ's factors) is nil to this."""


def check_planning_crs(text: str, longitude, latitude) -> None:
    """Refuse a planning CRS that would distort the block (SPEC §18): its area of use must hold the points
    (WGS 84 degrees: the block's vertices), and it must be conformal with its scale within
    `MAX_SCALE_ERROR` of 1 at every one of them.

    Raises
    ------
    PlanError
        Naming the CRS, the rule and the error where it is worst (EPSG:3857 at 41° N: +32.5 %).
    """
    lon, lat = np.asarray(longitude, dtype=float).ravel(), np.asarray(latitude, dtype=float).ravel()
    if lon.size > 2000:  # the scale of TM, Mercator and conics is extreme on the boundary: every k-th vertex
        keep = np.unique(np.r_[np.linspace(0, lon.size - 1, 2000).astype(int), np.argmin(lon), np.argmax(lon),
                               np.argmin(lat), np.argmax(lat)])
        lon, lat = lon[keep], lat[keep]
    _check_planning_crs(text, tuple(lon.tolist()), tuple(lat.tolist()))


@lru_cache(maxsize=256)
def _check_planning_crs(text: str, lon: tuple[float, ...], lat: tuple[float, ...]) -> None:
    crs = planning_crs(text)
    lon_a, lat_a = np.array(lon), np.array(lat)
    use = crs.area_of_use
    if use is not None and not _within_area(lon_a, lat_a, use.west, use.south, use.east, use.north):
        raise PlanError("crs", text, f"has an area of use ({_degrees(use.west, use.south)} to "
                                     f"{_degrees(use.east, use.north)}) that does not hold the block: use a CRS whose "
                                     f"area of use holds it, such as its UTM zone ({_suggestion(lon_a, lat_a)})")
    from pyproj import Proj

    factors = Proj(crs).get_factors(lon_a, lat_a, errcheck=False)
    k = np.asarray(factors.parallel_scale, dtype=float)
    h = np.asarray(factors.meridional_scale, dtype=float)
    if not (np.all(np.isfinite(k)) and np.all(np.isfinite(h))):
        raise PlanError("crs", text, "cannot project every point of the block")
    worst = int(np.argmax(np.abs(k - 1.0)))
    error = k[worst] - 1.0
    if abs(error) > MAX_SCALE_ERROR:
        raise PlanError("crs", text, f"has a scale error of {error:+.1%} over the block (at "
                                     f"{_degrees(lon_a[worst], lat_a[worst])}): lengths and areas would be off by "
                                     f"that much; a planning CRS must stay within {MAX_SCALE_ERROR:.1%}, such as the "
                                     f"block's UTM zone ({_suggestion(lon_a, lat_a)})")
    angular = np.asarray(factors.angular_distortion, dtype=float)
    if np.max(np.abs(angular)) > MAX_ANGULAR_DISTORTION_DEG or np.max(np.abs(h / k - 1.0)) > 1e-6:
        raise PlanError("crs", text, f"is not conformal (angles are distorted by up to {np.max(angular):.2g}° over the "
                                     "block): a planning CRS must keep angles, such as the block's UTM zone "
                                     f"({_suggestion(lon_a, lat_a)})")


def _within_area(lon: np.ndarray, lat: np.ndarray, west: float, south: float, east: float, north: float) -> bool:
    tolerance = 1e-6
    if not np.all((lat >= south - tolerance) & (lat <= north + tolerance)):
        return False
    if west <= east:
        return bool(np.all((lon >= west - tolerance) & (lon <= east + tolerance)))
    return bool(np.all((lon >= west - tolerance) | (lon <= east + tolerance)))  # across the antimeridian


def _degrees(lon: float, lat: float) -> str:
    return f"{abs(lat):.1f}° {'N' if lat >= 0 else 'S'}, {abs(lon):.1f}° {'E' if lon >= 0 else 'W'}"


def _suggestion(lon: np.ndarray, lat: np.ndarray) -> str:
    middle = lon[0] + ((lon - lon[0] + 180.0) % 360.0 - 180.0).mean()
    return utm_crs_for((middle + 180.0) % 360.0 - 180.0, float(lat.mean()))


def crs_from_wkt(wkt: str, where: str) -> CRS:
    """The CRS of a ``.prj`` file's WKT, or `PlanError` naming ``where``."""
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    refuse_file_references(wkt, where)
    try:
        return CRS.from_wkt(wkt)
    except CRSError as error:
        raise PlanError("", where, f"{where}: the .prj cannot be read as a coordinate reference system ({error})") \
            from None
