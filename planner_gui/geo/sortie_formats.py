"""A job's sorties out (SPEC §17): the ``sorties --json`` summary, and CSV, GeoJSON, KML and GPX files.

Every feature is a ferry leg (base to the first line, between blocks, last line back to the base, along
the great circle) or a line in flying order, its first vertex where it is entered (the direction as flown);
each carries ``kind`` (``"ferry"`` or ``"line"``), ``sortie`` and ``day``, a line also ``block`` and
``line`` (its number in the block's plan).  In GeoJSON and KML a leg or line that crosses the antimeridian
is cut there into the parts of one MultiLineString / MultiGeometry (`geo.antimeridian`).  Writers return
``{suffix: bytes}``.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from typing import Any
from xml.sax.saxutils import escape

from ..core.sorties import Wind
from .antimeridian import split_at_antimeridian
from .sortie_plan import GEOD, SortiePlan, ferry_hours

FORMATS = (".csv", ".geojson", ".kml", ".gpx")
CSV_COLUMNS = ("kind", "sortie", "day", "order", "block", "line", "start_lat", "start_lon", "end_lat", "end_lon",
               "length_m", "hours", "heading_deg", "look", "altitude_m", "turn_before_h")
FERRY_POINT_SPACING_M = 20_000.0


@dataclass(frozen=True)
class SortieFeature:
    """One ferry leg or line: what it is, its sortie and day, its points as (lon, lat), and its figures."""

    kind: str
    sortie: int
    day: int
    order: int
    """Its place among the sortie's features, from 1."""
    block: str
    line: int | None
    points: tuple[tuple[float, float], ...]
    length_m: float
    hours: float
    heading_deg: float
    look: str
    altitude_m: float
    name: str
    turn_before_h: float = 0.0
    """A line's: the turn into it from the block's line before (0 after a ferry).  A sortie's ferries, lines and
    these add up to its flight hours (SPEC §17's ``flight_h``)."""

    def properties(self) -> dict[str, Any]:
        data: dict[str, Any] = {"kind": self.kind, "sortie": self.sortie, "day": self.day, "order": self.order,
                                "length_m": round(self.length_m, 3), "hours": round(self.hours, 6),
                                "name": self.name}
        if self.kind == "line":
            data.update(block=self.block, line=self.line, heading_deg=round(self.heading_deg, 3), look=self.look,
                        altitude_m=self.altitude_m, turn_before_h=round(self.turn_before_h, 6))
        return data


def _ferry(sortie: int, day: int, order: int, a: tuple[float, float], b: tuple[float, float],
           speed_kmh: float, name: str, wind: Wind = Wind()) -> SortieFeature:
    azimuth, _back, distance = GEOD.inv(a[0], a[1], b[0], b[1])
    count = int(distance // FERRY_POINT_SPACING_M)
    middle = GEOD.npts(a[0], a[1], b[0], b[1], count) if count > 0 else []
    points = (a, *((float(lon), float(lat)) for lon, lat in middle), b)
    return SortieFeature("ferry", sortie, day, order, "", None, points, float(distance),
                         ferry_hours(a, b, speed_kmh, wind), float(azimuth) % 360.0, "", 0.0, name)


def sortie_features(plan: SortiePlan, ferry_speed_kmh: float) -> list[SortieFeature]:
    """Every sortie's ferry legs and lines, in the order flown."""
    features: list[SortieFeature] = []
    home = (plan.base.lon, plan.base.lat)
    for sortie in plan.sorties:
        order = 0
        add = features.append
        previous = None
        for index in sortie.lines:
            flown = plan.lines[index]
            # plan.links[k] joins lines k and k + 1; a sortie's lines follow one another.
            assert previous is None or plan.lines[index - 1] is previous
            link = plan.links[index - 1] if previous is not None else None
            turn = link.hours if link is not None and link.kind == "turn" else 0.0
            if previous is None:
                order += 1
                add(_ferry(sortie.number, sortie.day, order, home, flown.entry_lonlat, ferry_speed_kmh,
                           f"Sortie {sortie.number}: {plan.base.name} to {flown.block}", plan.wind))
            elif previous.block != flown.block:
                order += 1
                add(_ferry(sortie.number, sortie.day, order, previous.exit_lonlat, flown.entry_lonlat,
                           ferry_speed_kmh, f"Sortie {sortie.number}: {previous.block} to {flown.block}", plan.wind))
            order += 1
            line = flown.flight_line
            add(SortieFeature("line", sortie.number, sortie.day, order, flown.block, flown.line,
                              (flown.start_lonlat, flown.end_lonlat), line.length_m,
                              line.flown_m / 1000.0 / flown.ground_speed_kmh, flown.track_deg, line.look,
                              line.altitude_m, f"Sortie {sortie.number}: {flown.block} line {flown.line}", turn))
            previous = flown
        assert previous is not None
        order += 1
        add(_ferry(sortie.number, sortie.day, order, previous.exit_lonlat, home, ferry_speed_kmh,
                   f"Sortie {sortie.number}: {previous.block} to {plan.base.name}", plan.wind))
    return features


def sorties_summary(plan: SortiePlan) -> dict[str, Any]:
    """The ``sorties --json`` object of SPEC §17 (hours rounded to the second)."""
    def hours(value: float) -> float:
        return round(value, 6)

    return {
        "base": plan.base.name,
        "turn_radius_m": round(plan.turn_radius_m, 3),
        "sorties": [{
            "number": s.number, "day": s.day,
            "lines": [{"block": plan.lines[i].block, "line": plan.lines[i].line} for i in s.lines],
            "ferry_out_h": hours(s.ferry_out_h), "transfer_h": hours(s.transfer_h), "on_line_h": hours(s.on_line_h),
            "turns_h": hours(s.turns_h), "ferry_back_h": hours(s.ferry_back_h), "flight_h": hours(s.flight_h),
            "reserve_left_h": hours(s.reserve_left_h),
        } for s in plan.sorties],
        "flying_days": plan.days.flying_days,
        "days_on_site": plan.days.days_on_site,
        "standby_days": plan.days.standby_days,
        "crew_days": plan.days.crew_days,
        "flight_hours": hours(plan.flight_hours),
        "ferry_hours": hours(plan.ferry_hours),
        "turn_hours": hours(plan.turn_hours),
        "on_line_hours": hours(plan.on_line_hours),
        "order": plan.order,
        "file_order_flight_hours": hours(plan.file_order_hours),
    }


def _geojson_geometry(f: SortieFeature) -> dict[str, Any]:
    """A LineString, or a MultiLineString of its parts when it crosses the antimeridian (RFC 7946 §3.1.9)."""
    parts = [[[lon, lat, f.altitude_m] if f.kind == "line" else [lon, lat] for lon, lat in part]
             for part in split_at_antimeridian(f.points)]
    if len(parts) == 1:
        return {"type": "LineString", "coordinates": parts[0]}
    return {"type": "MultiLineString", "coordinates": parts}


def geojson(features: list[SortieFeature]) -> bytes:
    collection = {"type": "FeatureCollection", "features": [{
        "type": "Feature", "geometry": _geojson_geometry(f), "properties": f.properties()} for f in features]}
    return json.dumps(collection, indent=1, ensure_ascii=False).encode("utf-8")


def csv_table(features: list[SortieFeature]) -> bytes:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\r\n")
    writer.writerow(CSV_COLUMNS)
    for f in features:
        (lon0, lat0), (lon1, lat1) = f.points[0], f.points[-1]
        writer.writerow([f.kind, f.sortie, f.day, f.order, f.block, "" if f.line is None else f.line,
                         f"{lat0:.8f}", f"{lon0:.8f}", f"{lat1:.8f}", f"{lon1:.8f}", f"{f.length_m:.3f}",
                         f"{f.hours:.6f}", f"{f.heading_deg:.3f}", f.look, f"{f.altitude_m:.1f}",
                         f"{f.turn_before_h:.6f}" if f.kind == "line" else ""])
    return buffer.getvalue().encode("utf-8")


def kml(features: list[SortieFeature], name: str) -> bytes:
    styles = ('<Style id="line"><LineStyle><color>ffb27200</color><width>3</width></LineStyle></Style>'
              '<Style id="ferry"><LineStyle><color>ff3c14dc</color><width>2</width></LineStyle></Style>')
    folders: dict[int, list[str]] = {}
    for f in features:
        extended = "".join(f'<Data name="{escape(k)}"><value>{escape(str(v))}</value></Data>'
                           for k, v in f.properties().items())
        mode = "absolute" if f.kind == "line" else "clampToGround"
        strings = [f"<LineString><tessellate>1</tessellate><altitudeMode>{mode}</altitudeMode><coordinates>"
                   + " ".join(f"{lon:.8f},{lat:.8f},{f.altitude_m:.1f}" for lon, lat in part)
                   + "</coordinates></LineString>" for part in split_at_antimeridian(f.points)]
        # Across the antimeridian: its parts in one MultiGeometry, as GeoJSON's MultiLineString.
        geometry = strings[0] if len(strings) == 1 else f"<MultiGeometry>{''.join(strings)}</MultiGeometry>"
        folders.setdefault(f.sortie, []).append(
            f"<Placemark><name>{escape(f.name)}</name><styleUrl>#{f.kind}</styleUrl>"
            f"<ExtendedData>{extended}</ExtendedData>{geometry}</Placemark>")
    body = "".join(f"<Folder><name>Sortie {number}</name>{''.join(items)}</Folder>" for number, items in folders.items())
    return ('<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
            f"<name>{escape(name)}</name>{styles}{body}</Document></kml>").encode("utf-8")


def gpx(features: list[SortieFeature], name: str) -> bytes:
    parts = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<gpx version="1.1" creator="Stereo Radar Flight Planner" xmlns="http://www.topografix.com/GPX/1/1">',
             f"<metadata><name>{escape(name)}</name></metadata>"]
    for number, f in enumerate(features, start=1):
        turn = f", after a turn of {f.turn_before_h:.2f} h" if f.turn_before_h > 0 else ""
        parts.append(f"<rte><name>{escape(f.name)}</name><desc>{escape(f.kind)}, sortie {f.sortie}, day {f.day}, "
                     f"{f.length_m / 1000:.2f} km, {f.hours:.2f} h{turn}</desc><number>{number}</number>"
                     f"<type>{escape(f.kind)}</type>")
        for k, (lon, lat) in enumerate(f.points):
            elevation = f"<ele>{f.altitude_m:.1f}</ele>" if f.kind == "line" else ""
            parts.append(f'<rtept lat="{lat:.8f}" lon="{lon:.8f}">{elevation}<name>{number}.{k + 1}</name></rtept>')
        parts.append("</rte>")
    parts.append("</gpx>")
    return "\n".join(parts).encode("utf-8")


def sortie_file(plan: SortiePlan, ferry_speed_kmh: float, suffix: str, name: str) -> bytes:
    """The sorties as one file in the format of ``suffix`` (one of `FORMATS`)."""
    features = sortie_features(plan, ferry_speed_kmh)
    if suffix == ".geojson":
        return geojson(features)
    if suffix == ".csv":
        return csv_table(features)
    if suffix == ".kml":
        return kml(features, name)
    if suffix == ".gpx":
        return gpx(features, name)
    raise ValueError(f"not a sorties format: {suffix}")
