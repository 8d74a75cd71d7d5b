"""Reading DEMs: ESRI ASCII grids and GeoTIFFs, georeferencing, NODATA, bilinear sampling, bad files."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tifffile

from planner_gui.core.plan_error import PlanError
from planner_gui.terrain.dem import Dem, read_dem

UTM16_PRJ = ('PROJCS["WGS_1984_UTM_Zone_16N",GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984",SPHEROID["WGS_1984",'
             '6378137.0,298.257223563]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],'
             'PROJECTION["Transverse_Mercator"],PARAMETER["False_Easting",500000.0],PARAMETER["False_Northing",0.0],'
             'PARAMETER["Central_Meridian",-87.0],PARAMETER["Scale_Factor",0.9996],PARAMETER["Latitude_Of_Origin",0.0],'
             'UNIT["Meter",1.0]]')


def write_asc(path, rows, header_extra="", prj=None, corner=(700000.0, 4000000.0), cellsize=30.0, nodata=-9999):
    values = np.asarray(rows)
    text = (f"ncols {values.shape[1]}\nnrows {values.shape[0]}\nxllcorner {corner[0]}\nyllcorner {corner[1]}\n"
            f"cellsize {cellsize}\n" + (f"NODATA_value {nodata}\n" if nodata is not None else "") + header_extra
            + "\n".join(" ".join(str(v) for v in row) for row in values) + "\n")
    path.write_text(text)
    if prj:
        path.with_suffix(".prj").write_text(prj)
    return path


def test_ascii_grid_row_zero_is_north_and_nodata_is_nan(tmp_path):
    path = write_asc(tmp_path / "d.asc", [[1, 2, 3], [4, -9999, 6]], prj=UTM16_PRJ)
    dem = read_dem(path)
    assert dem.shape == (2, 3)
    xs, ys = dem.centres()
    # Lower-left corner (700000, 4000000), 30 m cells, two rows: the first row's centres at 4000045.
    assert xs.tolist() == [700015.0, 700045.0, 700075.0]
    assert ys.tolist() == [4000045.0, 4000015.0]
    assert dem.heights_m[0].tolist() == [1, 2, 3]
    assert math.isnan(dem.heights_m[1, 1])
    assert "UTM" in dem.crs and dem.notes == ()


def test_ascii_grid_without_prj_is_taken_as_wgs84_and_says_so(tmp_path):
    path = write_asc(tmp_path / "g.asc", [[1, 2], [3, 4]], corner=(-84.0, 36.0), cellsize=0.001)
    dem = read_dem(path)
    assert dem.crs == "EPSG:4326" and dem.is_geographic
    assert "no .prj" in dem.notes[0] and "WGS 84" in dem.notes[0]


def test_ascii_grid_with_centre_registration(tmp_path):
    path = tmp_path / "c.asc"
    path.write_text("ncols 2\nnrows 1\nxllcenter 15\nyllcenter 15\ncellsize 10\n1 2\n")
    path.with_suffix(".prj").write_text(UTM16_PRJ)
    dem = read_dem(path)
    assert (dem.x0, dem.y0) == (10.0, 20.0)


def test_bilinear_sampling_between_cells_and_nodata_propagating(tmp_path):
    path = write_asc(tmp_path / "b.asc", [[0, 10, 20], [30, 40, -9999]], prj=UTM16_PRJ, corner=(0, 0), cellsize=10)
    dem = read_dem(path)
    # Centres: (5, 15) = 0, (15, 15) = 10, (5, 5) = 30, (15, 5) = 40.  A quarter of the way right, half down:
    # top 0 + 0.25·10 = 2.5, bottom 30 + 0.25·10 = 32.5, halfway 17.5.
    heights, outside = dem.sample(np.array([7.5, 20.0, 45.0]), np.array([10.0, 10.0, 10.0]))
    assert heights[0] == pytest.approx(17.5)
    assert math.isnan(heights[1])  # touches the NODATA cell (25, 5)
    assert outside.tolist() == [False, False, True] and math.isnan(heights[2])
    # Between the outer centres and the edge the edge cell holds.
    edge, outside = dem.sample(np.array([1.0]), np.array([19.0]))
    assert edge[0] == 0.0 and not outside[0]


@pytest.mark.parametrize("text, words", [
    ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5\n", "holds 5 heights"),
    ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 x\n", "other than numbers"),
    ("nrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n", "no ncols"),
    ("ncols 2.5\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n", "whole number"),
    ("ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 0\n1 2\n", "positive cellsize"),
    ("ncols 2\nnrows 1\ncellsize 1\n1 2\n", "xllcorner"),
    ("\x00\x01garbage", "no ncols"),
])
def test_bad_ascii_grids_are_refused_in_one_message_naming_the_file(tmp_path, text, words):
    path = tmp_path / "bad.asc"
    path.write_text(text)
    with pytest.raises(PlanError) as caught:
        read_dem(path)
    assert str(path) in caught.value.message and words in caught.value.message
    assert "\n" not in caught.value.message


def test_a_header_declaring_too_many_cells_is_refused_before_reading(tmp_path):
    path = tmp_path / "huge.asc"
    # No heights at all: a reader that read them first would say "truncated", not "more than".
    path.write_text("ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 1\n")
    with pytest.raises(PlanError, match="10,000,000,000 cells: more than the 25,000,000"):
        read_dem(path)
    write_asc(tmp_path / "small.asc", [[1, 2, 3]], prj=UTM16_PRJ)
    with pytest.raises(PlanError, match="more than the 2 the planner reads at once.*convert it to a GeoTIFF"):
        read_dem(tmp_path / "small.asc", max_cells=2)


def test_missing_and_unknown_files(tmp_path):
    with pytest.raises(PlanError, match="does not exist"):
        read_dem(tmp_path / "nothing.asc")
    (tmp_path / "d.xyz").write_text("hello, world")
    with pytest.raises(PlanError, match="is not a raster GDAL reads"):
        read_dem(tmp_path / "d.xyz")


def geotiff(path, data, epsg=32616, key=3072, tie=(700000.0, 4000060.0), scale=30.0, nodata=None,
            compression=None, raster_type=1):
    """A GeoTIFF written tag by tag (not by GDAL): GTModelTypeGeoKey (1 projected, 2 geographic), the raster
    type, the EPSG code."""
    model = 1 if key == 3072 else 2
    keys = [1, 1, 0, 3, 1024, 0, 1, model, 1025, 0, 1, raster_type, key, 0, 1, epsg]
    extratags = [(33550, "d", 3, (scale, scale, 0.0), False), (33922, "d", 6, (0, 0, 0, tie[0], tie[1], 0), False),
                 (34735, "H", len(keys), keys, False)]
    if nodata is not None:
        extratags.append((42113, "s", 0, str(nodata), False))
    tifffile.imwrite(path, np.asarray(data), compression=compression, extratags=extratags)
    return path


@pytest.mark.parametrize("compression", [None, "zlib"])
def test_geotiff_uncompressed_and_deflate_with_geokeys_and_nodata(tmp_path, compression):
    data = np.array([[100, 200, 300], [400, -32768, 600]], dtype=np.int16)
    dem = read_dem(geotiff(tmp_path / "d.tif", data, nodata=-32768, compression=compression))
    assert dem.crs == "EPSG:32616"
    assert (dem.x0, dem.y0, dem.dx, dem.dy) == (700000.0, 4000060.0, 30.0, 30.0)
    assert dem.heights_m[0].tolist() == [100, 200, 300] and math.isnan(dem.heights_m[1, 1])
    xs, ys = dem.centres()
    assert xs[0] == 700015.0 and ys[0] == 4000045.0


def test_geotiff_geographic_and_pixel_is_point(tmp_path):
    data = np.zeros((2, 2), dtype=np.float32)
    dem = read_dem(geotiff(tmp_path / "g.tif", data, epsg=4326, key=2048, tie=(-84.0, 36.0), scale=0.01,
                           raster_type=2))
    assert dem.crs == "EPSG:4326"
    # PixelIsPoint: the tie point is the first pixel's centre, so the corner is half a cell up and left.
    assert dem.x0 == pytest.approx(-84.005) and dem.y0 == pytest.approx(36.005)


def test_geotiff_without_georeferencing_or_crs_is_refused(tmp_path):
    plain = tmp_path / "plain.tif"
    tifffile.imwrite(plain, np.zeros((2, 2), dtype=np.float32))
    with pytest.raises(PlanError, match="no georeferencing"):
        read_dem(plain)
    # ProjectedCSTypeGeoKey = user-defined with nothing else to define it: no CRS to read, refused (the old
    # reader's rule, now GDAL's reading of it).
    user = geotiff(tmp_path / "user.tif", np.zeros((2, 2), dtype=np.float32), epsg=32767)
    with pytest.raises(PlanError) as caught:
        read_dem(user)
    assert str(user) in caught.value.message and "CRS" in caught.value.message
    assert "\n" not in caught.value.message


def test_too_large_geotiff_refused_before_reading(tmp_path):
    path = geotiff(tmp_path / "big.tif", np.zeros((20, 30), dtype=np.float32))
    with pytest.raises(PlanError, match="20 × 30 = 600 cells: more than the 100"):
        read_dem(path, max_cells=100)


def test_truncated_and_garbage_geotiffs_are_refused_naming_the_file(tmp_path):
    path = geotiff(tmp_path / "t.tif", np.arange(20000, dtype=np.float32).reshape(100, 200))
    data = path.read_bytes()
    cut = tmp_path / "cut.tif"
    cut.write_bytes(data[: len(data) // 2])
    garbage = tmp_path / "garbage.tif"
    garbage.write_bytes(b"II*\x00" + b"\xff" * 64)
    for bad in (cut, garbage):
        with pytest.raises(PlanError) as caught:
            read_dem(bad)
        assert str(bad) in caught.value.message and "\n" not in caught.value.message


def test_the_example_dem_as_ascii_grid_and_deflate_geotiff_is_the_same_grid():
    from planner_gui.resources import resources_dir

    folder = resources_dir() / "examples" / "terrain"
    asc, tif = read_dem(folder / "jacksboro.asc"), read_dem(folder / "jacksboro.tif")
    assert asc.shape == tif.shape == (344, 403)
    np.testing.assert_array_equal(asc.heights_m, tif.heights_m)
    for a, b in ((asc.x0, tif.x0), (asc.y0, tif.y0), (asc.dx, tif.dx)):
        assert a == pytest.approx(b, abs=1e-9)
    # matplotlib's sample data: xmin −84.41375, first row's (northern) latitude 36.73291667, 1/1200°.
    assert (asc.x0, asc.y0) == (pytest.approx(-84.41375), pytest.approx(36.7329166667))
    assert asc.is_geographic and tif.crs == "EPSG:4326"


def test_cell_size_in_metres_from_degrees_at_the_middle_latitude_and_from_a_projected_unit(tmp_path):
    # 3″ cells centred at 60° N: a degree of longitude is half one of latitude there (cos 60° = ½).
    three_seconds = 3.0 / 3600.0
    geographic = read_dem(write_asc(tmp_path / "g.asc", [[1, 2], [3, 4]], corner=(10.0, 60.0 - three_seconds),
                                    cellsize=three_seconds))
    east, north = geographic.cell_size_m()
    assert north == pytest.approx(three_seconds * 111_320.0, rel=1e-12)
    assert east == pytest.approx(north / 2, rel=1e-9)
    assert read_dem(write_asc(tmp_path / "u.asc", [[1, 2], [3, 4]], prj=UTM16_PRJ)).cell_size_m() == (30.0, 30.0)
    # EPSG:2276, Texas North Central in US survey feet: 100 ft cells are 30.48006 m.
    feet = Dem(np.zeros((2, 2), dtype=np.float32), 2_400_000.0, 7_000_000.0, 100.0, 100.0, "EPSG:2276")
    assert feet.cell_size_m() == pytest.approx((30.480061, 30.480061), rel=1e-6)
