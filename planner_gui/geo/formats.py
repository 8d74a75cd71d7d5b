"""Flight lines out: GeoJSON, KML, KMZ, Shapefile, CSV and GPX (SPEC §11), as bytes per file.

Each writer returns ``{suffix: bytes}`` (a Shapefile is four files); the caller writes them atomically.
Coordinates leave the planning CRS here, at the edge: WGS 84 longitude/latitude, with the planning CRS's
easting/northing beside them in the CSV and the Shapefile.
"""

from __future__ import annotations

import csv
import io
import json
import zipfile
from dataclasses import dataclass
from xml.sax.saxutils import escape

import numpy as np
import shapefile
import shapely
from pyproj import CRS
from shapely.geometry import mapping
from shapely.geometry.base import BaseGeometry

from ..core.plan import FlightLine
from .crs import to_wgs84
from .layout import LocatedPlan

FORMATS = (".geojson", ".kml", ".kmz", ".shp", ".csv", ".gpx")
CSV_COLUMNS = ("line", "set", "start_lat", "start_lon", "end_lat", "end_lon", "start_easting", "start_northing",
               "end_easting", "end_northing", "altitude_m", "heading_deg", "look", "length_m")
# dBASE field names hold at most 10 characters: the Shapefile's names for the CSV's columns.
DBF_NAMES = dict(zip(CSV_COLUMNS, ("line", "set", "start_lat", "start_lon", "end_lat", "end_lon", "start_e",
                                   "start_n", "end_e", "end_n", "alt_m", "heading", "look", "length_m")))


@dataclass(frozen=True)
class LineRecord:
    """One flight line at the edge: its numbers and its ends in both coordinate systems."""

    line: int
    set: str
    start_lat: float
    start_lon: float
    end_lat: float
    end_lon: float
    start_easting: float
    start_northing: float
    end_easting: float
    end_northing: float
    altitude_m: float
    heading_deg: float
    look: str
    length_m: float

    def row(self) -> tuple:
        return tuple(getattr(self, name) for name in CSV_COLUMNS)

    def parts(self) -> list[list[tuple[float, float]]]:
        """The line as [lon, lat] parts: one, or two split at ±180° when it crosses the antimeridian."""
        return _line_parts((self.start_lon, self.start_lat), (self.end_lon, self.end_lat))


def _line_parts(start: tuple[float, float], end: tuple[float, float]) -> list[list[tuple[float, float]]]:
    (lon0, lat0), (lon1, lat1) = start, end
    if abs(lon1 - lon0) <= 180.0:
        return [[start, end]]
    # Unwrapped, the line runs the short way; it meets the antimeridian at a latitude between its ends.
    east = lon1 + 360.0 if lon1 < lon0 else lon1 - 360.0
    edge = 180.0 if east > lon0 else -180.0
    lat = lat0 + (lat1 - lat0) * (edge - lon0) / (east - lon0)
    return [[start, (edge, lat)], [(-edge, lat), end]]


def _split_at_antimeridian(geometry: BaseGeometry) -> BaseGeometry:
    """A lon/lat geometry whose longitudes jump across ±180° (a block over the antimeridian) as the parts
    each side of it (RFC 7946 §3.1.9), so that GIS software does not draw it around the world."""
    lon = shapely.get_coordinates(geometry)[:, 0]
    if lon.size == 0 or lon.max() - lon.min() <= 180.0:
        return geometry

    def unwrapped(coordinates: np.ndarray) -> np.ndarray:
        return np.column_stack([np.where(coordinates[:, 0] < 0.0, coordinates[:, 0] + 360.0, coordinates[:, 0]),
                                coordinates[:, 1:]])

    whole = shapely.transform(geometry, unwrapped, include_z=geometry.has_z)
    west = whole.intersection(shapely.box(-180.0, -90.0, 180.0, 90.0))
    east = shapely.transform(whole.intersection(shapely.box(180.0, -90.0, 540.0, 90.0)),
                             lambda c: np.column_stack([c[:, 0] - 360.0, c[:, 1:]]))
    return shapely.union(west, east) if not (west.is_empty or east.is_empty) else (east if west.is_empty else west)


def line_heading_deg(line: FlightLine, block_heading_deg: float) -> float:
    """Grid bearing of the direction flown: set A along the block's heading, set B at +90°."""
    base = block_heading_deg + (90.0 if line.set == "B" else 0.0)
    return (base + (0.0 if line.direction > 0 else 180.0)) % 360.0


def line_records(plan: LocatedPlan) -> list[LineRecord]:
    frame = plan.frame
    records = []
    for line in plan.lines:
        (x0, y0), (x1, y1) = line.endpoints_xy()
        (e0, e1), (n0, n1) = frame.to_en([x0, x1], [y0, y1])
        lon, lat = to_wgs84(frame.crs, [e0, e1], [n0, n1])
        records.append(LineRecord(
            line=line.number, set=line.set,
            start_lat=float(lat[0]), start_lon=float(lon[0]), end_lat=float(lat[1]), end_lon=float(lon[1]),
            start_easting=float(e0), start_northing=float(n0), end_easting=float(e1), end_northing=float(n1),
            altitude_m=line.altitude_m, heading_deg=line_heading_deg(line, frame.block.heading_deg),
            look=line.look, length_m=line.length_m,
        ))
    return records


def _lonlat_geometry(geometry: BaseGeometry, crs: str) -> dict:
    """A planning-CRS shapely geometry as a GeoJSON geometry in WGS 84."""
    def to_lonlat(coordinates: np.ndarray) -> np.ndarray:
        return np.column_stack(to_wgs84(crs, coordinates[:, 0], coordinates[:, 1]))

    return mapping(_split_at_antimeridian(shapely.transform(geometry, to_lonlat)))


def _polygons(geometry: dict) -> list[list[list[list[float]]]]:
    """The polygons (rings of [lon, lat]) of a GeoJSON Polygon, MultiPolygon or collection."""
    if geometry["type"] == "Polygon":
        return [geometry["coordinates"]]
    if geometry["type"] == "MultiPolygon":
        return list(geometry["coordinates"])
    if geometry["type"] == "GeometryCollection":
        return [p for g in geometry["geometries"] for p in _polygons(g)]
    return []


def features(plan: LocatedPlan) -> list[dict]:
    """The GeoJSON features of SPEC §11: lines, then the block, the swaths and the stereo coverage."""
    crs = plan.frame.crs
    out = []
    for record in line_records(plan):
        parts = [[[lon, lat, record.altitude_m] for lon, lat in part] for part in record.parts()]
        geometry = ({"type": "LineString", "coordinates": parts[0]} if len(parts) == 1 else
                    {"type": "MultiLineString", "coordinates": parts})
        out.append({"type": "Feature", "geometry": geometry,
                    "properties": {"kind": "line", "line": record.line, "set": record.set,
                                   "altitude_m": record.altitude_m, "heading_deg": round(record.heading_deg, 6),
                                   "look": record.look, "length_m": round(record.length_m, 3)}})
    block = plan.frame.block
    ring = [list(p) for p in block.polygon] + [list(block.polygon[0])]
    holes = [[list(p) for p in h] + [list(h[0])] for h in block.holes]
    outline = {"type": "Polygon", "coordinates": [ring, *holes]}
    if max(p[0] for p in ring) - min(p[0] for p in ring) > 180.0:  # across the antimeridian: in parts
        outline = mapping(_split_at_antimeridian(shapely.Polygon(ring, holes)))
    out.append({"type": "Feature", "geometry": outline,
                "properties": {"kind": "block", "heading_deg": block.heading_deg, "crs": crs,
                               "area_km2": round(plan.frame.area_km2, 6)}})
    for line, swath in zip(plan.lines, plan.swaths_en):
        out.append({"type": "Feature", "geometry": _lonlat_geometry(swath, crs),
                    "properties": {"kind": "swath", "line": line.number}})
    for polygon in _polygons(_lonlat_geometry(plan.stereo_en, crs)):
        out.append({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": polygon},
                    "properties": {"kind": "stereo", "stereo_share": round(plan.stereo_share, 6)}})
    return out


def geojson(plan: LocatedPlan) -> dict[str, bytes]:
    collection = {"type": "FeatureCollection", "features": features(plan)}
    return {".geojson": json.dumps(collection, indent=1).encode("utf-8")}


def csv_lines(plan: LocatedPlan) -> dict[str, bytes]:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\r\n")
    writer.writerow(CSV_COLUMNS)
    for record in line_records(plan):
        writer.writerow([f"{v:.8f}" if name.endswith(("_lat", "_lon")) else f"{v:.3f}" if isinstance(v, float) else v
                         for name, v in zip(CSV_COLUMNS, record.row())])
    return {".csv": buffer.getvalue().encode("utf-8")}


def gpx(plan: LocatedPlan, name: str) -> dict[str, bytes]:
    parts = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<gpx version="1.1" creator="Stereo Radar Flight Planner" xmlns="http://www.topografix.com/GPX/1/1">',
             f"<metadata><name>{escape(name)}</name></metadata>"]
    for record in line_records(plan):
        parts.append(f"<rte><name>Line {record.line}</name><desc>set {record.set}, look {record.look}, "
                     f"heading {record.heading_deg:.1f}°, {record.length_m / 1000:.2f} km</desc><number>{record.line}"
                     "</number>")
        for label, lat, lon in (("start", record.start_lat, record.start_lon), ("end", record.end_lat, record.end_lon)):
            parts.append(f'<rtept lat="{lat:.8f}" lon="{lon:.8f}"><ele>{record.altitude_m:.1f}</ele>'
                         f"<name>{record.line}{label[0].upper()}</name></rtept>")
        parts.append("</rte>")
    parts.append("</gpx>")
    return {".gpx": "\n".join(parts).encode("utf-8")}


def _kml_ring(ring: list[list[float]]) -> str:
    return " ".join(f"{lon:.8f},{lat:.8f},0" for lon, lat, *_ in ring)


def _kml_polygon(polygon: list, style: str, name: str, description: str = "") -> str:
    outer, *holes = polygon
    inner = "".join(f"<innerBoundaryIs><LinearRing><coordinates>{_kml_ring(h)}</coordinates></LinearRing>"
                    "</innerBoundaryIs>" for h in holes)
    return (f"<Placemark><name>{escape(name)}</name><description>{escape(description)}</description>"
            f"<styleUrl>#{style}</styleUrl><Polygon><tessellate>1</tessellate><outerBoundaryIs><LinearRing>"
            f"<coordinates>{_kml_ring(outer)}</coordinates></LinearRing></outerBoundaryIs>{inner}</Polygon></Placemark>")


def kml(plan: LocatedPlan, name: str) -> dict[str, bytes]:
    crs = plan.frame.crs
    styles = ('<Style id="line"><LineStyle><color>ffb27200</color><width>3</width></LineStyle></Style>'
              '<Style id="block"><LineStyle><color>ff333333</color><width>2</width></LineStyle>'
              '<PolyStyle><fill>0</fill></PolyStyle></Style>'
              '<Style id="swath"><LineStyle><color>40b27200</color></LineStyle><PolyStyle><color>30b27200</color>'
              '</PolyStyle></Style>'
              '<Style id="stereo"><LineStyle><color>80739e00</color></LineStyle><PolyStyle><color>60739e00</color>'
              '</PolyStyle></Style>')
    lines = []
    for record in line_records(plan):
        description = (f"Line {record.line}, set {record.set}: heading {record.heading_deg:.1f}°, look "
                       f"{record.look}, altitude {record.altitude_m:,.0f} m, {record.length_m / 1000:,.2f} km")
        strings = "".join("<LineString><altitudeMode>absolute</altitudeMode><coordinates>"
                          + " ".join(f"{lon:.8f},{lat:.8f},{record.altitude_m:.1f}" for lon, lat in part)
                          + "</coordinates></LineString>" for part in record.parts())
        if len(record.parts()) > 1:
            strings = f"<MultiGeometry>{strings}</MultiGeometry>"
        lines.append(f"<Placemark><name>Line {record.line}</name><description>{escape(description)}</description>"
                     f"<styleUrl>#line</styleUrl>{strings}</Placemark>")
    block_feature = next(f for f in features(plan) if f["properties"]["kind"] == "block")
    swaths = [_kml_polygon(p, "swath", f"Swath of line {line.number}")
              for line, swath in zip(plan.lines, plan.swaths_en)
              for p in _polygons(_lonlat_geometry(swath, crs))]
    stereo = [_kml_polygon(p, "stereo", "Stereo coverage", f"{plan.stereo_share:.1%} of the block")
              for p in _polygons(_lonlat_geometry(plan.stereo_en, crs))]
    folders = [("Flight lines", lines), ("Block", [_kml_polygon(p, "block", "Area of interest")
                                                  for p in _polygons(block_feature["geometry"])]),
               ("Swaths", swaths), ("Stereo coverage", stereo)]
    body = "".join(f"<Folder><name>{escape(title)}</name>{''.join(items)}</Folder>" for title, items in folders)
    text = ('<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
            f"<name>{escape(name)}</name>{styles}{body}</Document></kml>")
    return {".kml": text.encode("utf-8")}


def kmz(plan: LocatedPlan, name: str) -> dict[str, bytes]:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("doc.kml", kml(plan, name)[".kml"])
    return {".kmz": buffer.getvalue()}


def shapefile_lines(plan: LocatedPlan) -> dict[str, bytes]:
    shp, shx, dbf = io.BytesIO(), io.BytesIO(), io.BytesIO()
    with shapefile.Writer(shp=shp, shx=shx, dbf=dbf, shapeType=shapefile.POLYLINEZ) as writer:
        for name in CSV_COLUMNS:
            if name == "line":
                writer.field(DBF_NAMES[name], "N", 6, 0)
            elif name in ("set", "look"):
                writer.field(DBF_NAMES[name], "C", 8)
            else:
                writer.field(DBF_NAMES[name], "N", 19, 8 if name.endswith(("_lat", "_lon")) else 3)
        for record in line_records(plan):
            writer.linez([[[lon, lat, record.altitude_m] for lon, lat in part] for part in record.parts()])
            writer.record(*record.row())
    prj = CRS.from_epsg(4326).to_wkt(version="WKT1_ESRI")
    return {".shp": shp.getvalue(), ".shx": shx.getvalue(), ".dbf": dbf.getvalue(), ".prj": prj.encode("ascii")}


def flight_line_files(plan: LocatedPlan, suffix: str, name: str) -> dict[str, bytes]:
    """The files of one format (by ``suffix``, one of `FORMATS`), keyed by their suffixes."""
    writers = {".geojson": lambda: geojson(plan), ".kml": lambda: kml(plan, name), ".kmz": lambda: kmz(plan, name),
               ".shp": lambda: shapefile_lines(plan), ".csv": lambda: csv_lines(plan), ".gpx": lambda: gpx(plan, name)}
    return writers[suffix]()
