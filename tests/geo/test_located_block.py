"""The located block: lines over a polygon, the stereo coverage, the six formats and the AOI readers.

Geometry is checked with coordinates computed here: line directions and spacings from the exported
eastings/northings, a Monte Carlo of which lines see random points of the polygon, the same lines read
back from every format by readers written here (json, csv, ElementTree, pyshp), and GDAL's ogrinfo as an
independent reader where it is installed.
"""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
import shapefile
from pyproj import Transformer
from shapely.geometry import Point, Polygon

from planner_gui.core.plan_error import PlanError
from planner_gui.geo.aoi import read_aoi
from planner_gui.geo.formats import CSV_COLUMNS, DBF_NAMES, FORMATS, flight_line_files
from planner_gui.geo.layout import located_plan
from planner_gui.geo.located import make_block
from planner_gui.project import fileformat
from planner_gui.project.scenario import Scenario
from planner_gui.resources import resources_dir

RING = [(-122.61, 47.02), (-122.10, 47.02), (-122.10, 47.35), (-122.40, 47.45), (-122.61, 47.35)]
NEAR, W = 9_000.0, 37_000.0


def lines_from_csv(plan) -> list[dict]:
    text = flight_line_files(plan, ".csv", "t")[".csv"].decode()
    return list(csv.DictReader(io.StringIO(text)))


@pytest.mark.parametrize("heading", [0.0, 30.0, 117.5])
def test_lines_run_along_the_heading_and_are_spaced_as_the_mode_lays_them(heading):
    block = make_block(RING, heading_deg=heading)
    d = 12_333.0
    plan = located_plan(Scenario.create(coverage=3, spacing_m=d), block, 8_000.0)
    rows = lines_from_csv(plan)
    assert len(rows) >= 3
    along = np.array([math.sin(math.radians(heading)), math.cos(math.radians(heading))])
    positions = []
    for row in rows:
        start = np.array([float(row["start_easting"]), float(row["start_northing"])])
        end = np.array([float(row["end_easting"]), float(row["end_northing"])])
        direction = (end - start) / np.linalg.norm(end - start)
        assert abs(abs(direction @ along) - 1.0) < 1e-9  # parallel to the heading (either way flown)
        assert float(row["grid_bearing_deg"]) == pytest.approx((heading if direction @ along > 0 else heading + 180)
                                                               % 360)
        # Signed distance across the heading (to its right): the cross product with the along axis.
        positions.append(start[0] * along[1] - start[1] * along[0])
    gaps = np.diff(np.sort(positions))
    assert gaps == pytest.approx(np.full(len(gaps), d), abs=1e-3)
    # Flown back and forth: every line the other way from the one before.
    assert [row["look"] for row in rows] == ["right", "left"] * (len(rows) // 2) + ["right"] * (len(rows) % 2)


def _seeing(lines, points, swath=W, near=NEAR):
    """Ground range (toward the side each line looks, m) of every point from every line; NaN where unseen."""
    out = np.full((len(lines), len(points)), np.nan)
    for i, row in enumerate(lines):
        start = np.array([float(row["start_easting"]), float(row["start_northing"])])
        end = np.array([float(row["end_easting"]), float(row["end_northing"])])
        unit = (end - start) / np.linalg.norm(end - start)
        right = np.array([unit[1], -unit[0]])
        side = 1.0 if row["look"] == "right" else -1.0
        relative = points - start
        g = side * relative @ right
        t = relative @ unit
        seen = (g >= near - 1e-6) & (g <= near + swath + 1e-6) & (t >= -1e-6) & (t <= np.linalg.norm(end - start) + 1e-6)
        out[i] = np.where(seen, g, np.nan)
    return out


@pytest.mark.parametrize("spacing, heading", [(15_000.0, 20.0), (30_000.0, 0.0), (30_000.0, 75.0)])
def test_the_stereo_share_is_the_area_the_lines_give_pairs_over(spacing, heading):
    block = make_block(RING, heading_deg=heading)
    plan = located_plan(Scenario.create(spacing_m=spacing), block, 0.0)
    lines = lines_from_csv(plan)
    polygon = block.frame.polygon_en
    rng = np.random.default_rng(11)
    min_e, min_n, max_e, max_n = polygon.bounds
    candidates = np.column_stack([rng.uniform(min_e, max_e, 30_000), rng.uniform(min_n, max_n, 30_000)])
    inside = np.array([polygon.contains(Point(p)) for p in candidates])
    points = candidates[inside][:12_000]
    g = _seeing(lines, points)
    nearest = np.nanmin(np.where(np.isnan(g), np.inf, g), axis=0)
    # Stereo (n = 2): the nearest line seeing the point and a line exactly d farther, seeing it too.
    stereo = np.isfinite(nearest) & np.any(np.abs(g - (nearest + spacing)) < 1e-3, axis=0)
    assert stereo.mean() == pytest.approx(plan.stereo_share, abs=0.015)
    if spacing == 15_000.0:
        assert plan.stereo_share == pytest.approx(1.0) and stereo.all()
    # Every point of the polygon is seen by some line: the lines cover it.
    assert np.isfinite(nearest).all()


def _read_geojson_lines(data: bytes):
    features = json.loads(data)["features"]
    return [(f["properties"]["line"], f["geometry"]["coordinates"]) for f in features if f["properties"]["kind"] == "line"]


def _read_kml_lines(data: bytes):
    root = ElementTree.fromstring(data)
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    out = []
    for placemark in root.iter("{http://www.opengis.net/kml/2.2}Placemark"):
        text = placemark.find(".//k:LineString/k:coordinates", ns)
        if text is None:
            continue
        assert placemark.find(".//k:LineString/k:altitudeMode", ns).text == "absolute"
        number = int(placemark.find("k:name", ns).text.split()[-1])
        out.append((number, [[float(v) for v in p.split(",")] for p in text.text.split()]))
    return out


def _read_gpx_lines(data: bytes):
    ns = {"g": "http://www.topografix.com/GPX/1/1"}
    root = ElementTree.fromstring(data)
    return [(int(route.find("g:number", ns).text),
             [[float(p.get("lon")), float(p.get("lat")), float(p.find("g:ele", ns).text)] for p in route.findall("g:rtept", ns)])
            for route in root.findall("g:rte", ns)]


def _read_shapefile_lines(files: dict[str, bytes]):
    reader = shapefile.Reader(shp=io.BytesIO(files[".shp"]), shx=io.BytesIO(files[".shx"]), dbf=io.BytesIO(files[".dbf"]))
    out = []
    for shape, record in zip(reader.shapes(), reader.records()):
        points = [[x, y, z] for (x, y), z in zip(shape.points, shape.z)]
        out.append((int(record[DBF_NAMES["line"]]), points))
    return out


@pytest.mark.parametrize("heading", [0.0, 30.0, 117.5])
def test_the_heading_is_the_true_azimuth_the_grid_bearing_plus_the_meridian_convergence(heading):
    # SPEC §18: heading_deg is true (geodesic); grid_bearing_deg the grid's. In a transverse Mercator zone the
    # grid's north is turned from true north by the convergence γ = atan(tan(λ − λ0)·sin φ) (east of the
    # central meridian in the north: γ > 0, true azimuth = grid bearing + γ); a geodesic and the straight grid
    # line between the same ends part by the arc-to-chord correction, under 0.002° over these 40 km lines.
    block = make_block(RING, heading_deg=heading)  # UTM 10 N: λ0 = −123°
    plan = located_plan(Scenario.create(coverage=3, spacing_m=12_333.0), block, 8_000.0)
    convergences = []
    for row in lines_from_csv(plan):
        lon, lat = math.radians(float(row["start_lon"]) + 123.0), math.radians(float(row["start_lat"]))
        gamma = math.degrees(math.atan(math.tan(lon) * math.sin(lat)))
        convergences.append(abs(gamma))
        expected = (float(row["grid_bearing_deg"]) + gamma) % 360.0
        assert float(row["heading_deg"]) == pytest.approx(expected, abs=0.01)
    assert max(convergences) > 0.3  # the two differ here: a grid bearing taken for a heading would fail


def test_every_format_gives_the_same_lines(tmp_path):
    block = make_block(RING, heading_deg=30.0)
    plan = located_plan(Scenario.create(mode="right-angle", spacing_m=18_500.0), block, 6_000.0)
    rows = lines_from_csv(plan)
    expected = [(int(r["line"]), [[float(r["start_lon"]), float(r["start_lat"]), float(r["altitude_m"])],
                                  [float(r["end_lon"]), float(r["end_lat"]), float(r["altitude_m"])]]) for r in rows]
    # The CSV's E/N agree with its lon/lat, transformed here with pyproj on its own.
    to_lonlat = Transformer.from_crs(block.crs, "EPSG:4326", always_xy=True)
    for r in rows:
        lon, lat = to_lonlat.transform(float(r["start_easting"]), float(r["start_northing"]))
        assert (lon, lat) == pytest.approx((float(r["start_lon"]), float(r["start_lat"])), abs=1e-7)
    kmz = zipfile.ZipFile(io.BytesIO(flight_line_files(plan, ".kmz", "t")[".kmz"])).read("doc.kml")
    readers = {
        "geojson": _read_geojson_lines(flight_line_files(plan, ".geojson", "t")[".geojson"]),
        "kml": _read_kml_lines(flight_line_files(plan, ".kml", "t")[".kml"]),
        "kmz": _read_kml_lines(kmz),
        "gpx": _read_gpx_lines(flight_line_files(plan, ".gpx", "t")[".gpx"]),
        "shp": _read_shapefile_lines(flight_line_files(plan, ".shp", "t")),
    }
    if shutil.which("ogr2ogr"):  # GDAL's own ogr2ogr reads the GeoPackage and the FlatGeobuf
        for suffix in (".gpkg", ".fgb"):
            path = tmp_path / f"lines{suffix}"
            path.write_bytes(flight_line_files(plan, suffix, "t")[suffix])
            text = subprocess.run(["ogr2ogr", "-f", "GeoJSON", "/vsistdout/", str(path), "lines"], check=True,
                                  capture_output=True, text=True).stdout
            readers[suffix] = [(f["properties"]["line"], f["geometry"]["coordinates"])
                               for f in json.loads(text)["features"]]
            by_line = {int(r["line"]): r for r in rows}
            for feature in json.loads(text)["features"]:
                row = by_line[feature["properties"]["line"]]
                for name in ("heading_deg", "grid_bearing_deg", "length_m"):
                    assert feature["properties"][name] == pytest.approx(float(row[name]), abs=1e-3), name
    for name, lines in readers.items():
        assert [n for n, _ in lines] == [n for n, _ in expected], name
        for (_, got), (_, want) in zip(lines, expected):
            assert np.array(got) == pytest.approx(np.array(want), abs=1e-6), name
    assert CSV_COLUMNS == tuple(rows[0].keys())
    assert {r["set"] for r in rows} == {"A", "B"}


@pytest.mark.skipif(shutil.which("ogrinfo") is None, reason="GDAL's ogrinfo is not installed")
def test_gdal_reads_every_exported_format(tmp_path):
    block = make_block(RING, heading_deg=30.0)
    plan = located_plan(Scenario.create(), block, 6_000.0)
    for suffix in FORMATS:
        for extension, data in flight_line_files(plan, suffix, "t").items():
            (tmp_path / f"lines{extension}").write_bytes(data)
        result = subprocess.run(["ogrinfo", "-ro", "-so", "-al", str(tmp_path / f"lines{suffix}")],
                                capture_output=True, text=True, timeout=60)
        assert result.returncode == 0, (suffix, result.stderr)
        counts = [int(line.split(":")[1]) for line in result.stdout.splitlines() if "Feature Count" in line]
        assert plan.line_count in counts or sum(counts) >= plan.line_count, (suffix, result.stdout)


def _write_shapefile(path: Path, ring, crs: str) -> None:
    forward = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    projected = [forward.transform(lon, lat) for lon, lat in ring]
    with shapefile.Writer(str(path), shapeType=shapefile.POLYGON) as writer:
        writer.field("name", "C")
        writer.poly([projected[::-1] + [projected[-1]]])  # clockwise outer ring, closed
        writer.record("block")
    from pyproj import CRS

    path.with_suffix(".prj").write_text(CRS.from_user_input(crs).to_wkt(version="WKT1_ESRI"))


def test_the_same_polygon_from_any_format_gives_the_same_block(tmp_path):
    examples = resources_dir() / "examples" / "aoi"
    geojson = read_aoi(examples / "block7.geojson")
    kml = read_aoi(examples / "block7.kml")
    kmz_path = tmp_path / "block7.kmz"
    with zipfile.ZipFile(kmz_path, "w") as archive:
        archive.write(examples / "block7.kml", "doc.kml")
    kmz = read_aoi(kmz_path)
    shp_path = tmp_path / "block7.shp"
    _write_shapefile(shp_path, RING, "EPSG:32610")  # in UTM: the reader converts it back with the .prj
    shp = read_aoi(shp_path)
    blocks = [make_block(outer, holes=holes) for outer, holes in (geojson, kml, kmz, shp)]
    reference = Polygon(blocks[0].polygon)
    for block in blocks[1:]:
        assert Polygon(block.polygon).symmetric_difference(reference).area < 1e-12
        assert block.heading_deg == pytest.approx(blocks[0].heading_deg, abs=1e-6)
        assert block.crs == "EPSG:32610"


def test_the_default_heading_is_the_long_axis_and_the_crs_the_utm_zone():
    # A strip 0.5° wide and 0.1° tall at 47° N: its long axis runs east-west (grid bearing about 90°).
    block = make_block([(10.0, 47.0), (10.5, 47.0), (10.5, 47.1), (10.0, 47.1)])
    assert block.crs == "EPSG:32632"
    assert abs(block.heading_deg - 90.0) < 2.0
    south = make_block([(150.0, -33.0), (150.1, -33.0), (150.1, -33.5), (150.0, -33.5)])
    assert south.crs == "EPSG:32756" and min(south.heading_deg, 180 - south.heading_deg) < 2.0


@pytest.mark.parametrize("ring, words", [
    ([(0, 0), (1, 1), (1, 0), (0, 1)], "not a simple polygon"),
    ([(0, 0), (1, 1), (0, 0)], "three distinct points"),
    ([(0, 0), (200, 1), (1, 0)], "±180°"),
    ([(0, 0), (1, 0), (2, 0)], "not a simple polygon"),  # three points on a line
])
def test_bad_polygons_are_refused_in_one_line(ring, words):
    with pytest.raises(PlanError) as refused:
        make_block(ring)
    assert words in refused.value.message and "\n" not in refused.value.message


def test_hostile_and_broken_aoi_files_are_refused_naming_the_file(tmp_path):
    entity = tmp_path / "entity.kml"
    entity.write_text('<?xml version="1.0"?><!DOCTYPE kml [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
                      '<kml><Placemark><name>&x;</name></Placemark></kml>')
    with pytest.raises(PlanError, match="DTD or entities") as refused:
        read_aoi(entity)
    assert str(entity) in refused.value.message
    bomb = tmp_path / "bomb.kmz"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("doc.kml", b"\0" * (60 * 1024 * 1024))  # 60 MB of zeros pack to about 60 kB
    assert bomb.stat().st_size < 1_000_000
    with pytest.raises(PlanError, match="unpacks to more than"):
        read_aoi(bomb)
    empty = tmp_path / "points.geojson"
    empty.write_text(json.dumps({"type": "Feature", "geometry": {"type": "Point", "coordinates": [0, 0]}}))
    with pytest.raises(PlanError, match="holds no polygon"):
        read_aoi(empty)
    two = tmp_path / "two.geojson"
    square = [[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]]
    two.write_text(json.dumps({"type": "MultiPolygon", "coordinates": [square, square]}))
    # One feature of two polygons (SPEC §18: --part counts features; --polygon picks one of its polygons).
    with pytest.raises(PlanError, match="feature 1 holds 2 polygons"):
        read_aoi(two)
    assert read_aoi(two, polygon=2)[0][0] == (0.0, 0.0)
    bad_prj = tmp_path / "bad.shp"
    _write_shapefile(bad_prj, RING, "EPSG:32610")
    bad_prj.with_suffix(".prj").write_text("NOT A CRS")
    with pytest.raises(PlanError, match="prj"):
        read_aoi(bad_prj)
    with pytest.raises(PlanError, match="must be"):
        read_aoi(tmp_path / "block.txt")


def test_a_version_1_file_opens_unchanged_and_saves_as_version_2_with_its_block(tmp_path):
    source = resources_dir() / "examples" / "gems-1975.json"
    assert json.loads(source.read_text())["version"] == 1
    project = fileformat.load(source)
    assert project.block is None
    project.block = make_block(RING, heading_deg=30.0)
    project.block.extra["terrain"] = {"path": "dem/block7.asc"}
    target = tmp_path / "located.json"
    fileformat.save(project, target)
    data = json.loads(target.read_text())
    assert data["version"] == 3 and data["project"]["block"]["heading_deg"] == 30.0
    again = fileformat.load(target)
    assert again.block == project.block and again.block.extra == {"terrain": {"path": "dem/block7.asc"}}
    data["project"]["block"]["polygon"] = [[0, 0], [1, 1], [1, 0], [0, 1]]
    with pytest.raises(PlanError, match="project.block.polygon"):
        fileformat.loads(json.dumps(data).encode())


def test_typed_or_pasted_coordinates_read_as_a_ring():
    from planner_gui.geo.aoi import parse_coordinates

    typed = "-122.61, 47.02\n-122.10 47.02\n-122.10;47.35\n-122.61\t47.35\t120\n"
    assert parse_coordinates(typed) == [(-122.61, 47.02), (-122.10, 47.02), (-122.10, 47.35), (-122.61, 47.35)]
    wkt = "POLYGON ((-122.61 47.02, -122.10 47.02, -122.10 47.35, -122.61 47.02))"
    assert parse_coordinates(wkt)[:3] == [(-122.61, 47.02), (-122.10, 47.02), (-122.10, 47.35)]
    with pytest.raises(PlanError, match="line 2 is not a longitude and a latitude"):
        parse_coordinates("-122.61, 47.02\nforty-seven\n1, 2\n")


ACROSS_180 = [(179.8, -16.5), (-179.8, -16.5), (-179.8, -16.1), (179.8, -16.1)]


def _lonlat_segments(geometry: dict):
    """Every [lon, lat] pair of consecutive coordinates in a GeoJSON geometry."""
    def lines(coordinates, depth):
        if depth == 0:
            yield coordinates
        else:
            for c in coordinates:
                yield from lines(c, depth - 1)

    depth = {"LineString": 0, "MultiLineString": 1, "Polygon": 1, "MultiPolygon": 2}[geometry["type"]]
    for line in lines(geometry["coordinates"], depth):
        for a, b in zip(line, line[1:]):
            yield a, b


def test_a_block_across_the_antimeridian_is_exported_in_parts_each_side_of_it(tmp_path):
    # RFC 7946 §3.1.9: a geometry crossing ±180° is split there, or GIS software draws it around the world.
    # Checked here: no segment jumps over 180° of longitude, every longitude within ±180°, the block's parts
    # hold the ring's geodesic area, each line's parts its length, and GDAL reads the files.
    from pyproj import Geod

    # Heading 30° in a planning CRS centred on 180° (SPEC §18: a UTM zone's area of use ends there): the
    # lines cross the antimeridian obliquely.
    block = make_block(ACROSS_180, heading_deg=30.0)
    plan = located_plan(Scenario.create(altitude_m=6000.0, near_range_m=2000.0, swath_m=5000.0, spacing_m=2000.0,
                                        terrain_m=0.0, required_sigma_z_m=30.0), block, 0.0)
    data = json.loads(flight_line_files(plan, ".geojson", "t")[".geojson"])
    geod = Geod(ellps="WGS84")
    crossing = 0
    for feature in data["features"]:
        geometry = feature["geometry"]
        for (lon0, _lat0, *_), (lon1, _lat1, *_) in _lonlat_segments(geometry):
            assert -180.0 <= lon0 <= 180.0 and -180.0 <= lon1 <= 180.0
            assert abs(lon1 - lon0) < 180.0, feature["properties"]
        if feature["properties"]["kind"] == "line" and geometry["type"] == "MultiLineString":
            crossing += 1
            length = sum(geod.line_length([p[0] for p in part], [p[1] for p in part])
                         for part in geometry["coordinates"])
            assert length == pytest.approx(feature["properties"]["length_m"], rel=2e-3)  # UTM scale 3° off
    assert crossing > 0
    block_feature = next(f for f in data["features"] if f["properties"]["kind"] == "block")
    assert block_feature["geometry"]["type"] == "MultiPolygon"
    area = sum(abs(geod.polygon_area_perimeter([p[0] for p in polygon[0]], [p[1] for p in polygon[0]])[0])
               for polygon in block_feature["geometry"]["coordinates"])
    expected = abs(geod.polygon_area_perimeter([179.8, 180.2, 180.2, 179.8], [-16.5, -16.5, -16.1, -16.1])[0])
    assert area == pytest.approx(expected, rel=1e-5)  # the cut at 180° on the chord, not on the geodesic
    for suffix in (".geojson", ".kml", ".shp"):
        for extension, content in flight_line_files(plan, suffix, "t").items():
            (tmp_path / f"lines{extension}").write_bytes(content)
        if shutil.which("ogrinfo"):
            result = subprocess.run(["ogrinfo", "-ro", "-al", "-geom=SUMMARY", str(tmp_path / f"lines{suffix}")],
                                    capture_output=True, text=True, timeout=60)
            assert result.returncode == 0, (suffix, result.stderr)
    shp = shapefile.Reader(str(tmp_path / "lines.shp"))
    assert any(len(shape.parts) == 2 for shape in shp.shapes())
    assert all(-180.0 <= x <= 180.0 for shape in shp.shapes() for x, _y in shape.points)


def test_a_polygon_crossing_itself_is_refused_with_the_place_as_latitude_and_longitude():
    # The bow tie's diagonals cross at (0.5°, 0.5°) by hand; GEOS finds it in the planning CRS's metres.
    import re

    with pytest.raises(PlanError) as refused:
        make_block([(0, 0), (1, 1), (1, 0), (0, 1)])
    found = re.search(r"self-intersection near ([-\d.]+)°, ([-\d.]+)° \(latitude, longitude\)", refused.value.message)
    assert found, refused.value.message
    assert float(found.group(1)) == pytest.approx(0.5, abs=2e-3) and float(found.group(2)) == pytest.approx(0.5, abs=2e-3)
