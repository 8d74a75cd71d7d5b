"""Digital elevation models: any raster GDAL reads, through rasterio (SPEC §12, §18), and sampling one in
another CRS.

A `Dem` is a north-up grid: row 0 is the northern edge, cell (i, j) has its centre at
``(x0 + (j + ½)·dx, y0 − (i + ½)·dy)`` in the DEM's own CRS (``transform``, rasterio's `Affine`, says the
same).  Heights are metres, NaN where the file says NODATA.  `read_dem` reads the whole grid or only the
window under given bounds.  Every problem with a file is one `PlanError` naming the file.

GDAL reads GeoTIFF (any compression and predictor, tiled, COG, BigTIFF), SRTM ``.hgt``, DTED, ERDAS ``.img``,
VRT mosaics and the rest; the hostile-file guards stay in front of it (cell caps from the header, the
header against the file's size, no network: `planner_gui.geo.gdal`).  ESRI ASCII grids keep their own strict
reader: GDAL fills a truncated or garbled grid with zeros without a word; it gives them their CRS (``.prj``).

A height that is not a finite float32 (``inf``, ``-inf``, ``1e39``) is read as NODATA, and the `Dem`'s notes
say how many cells were: such values are fill values of some exporters, not heights; complex heights are
refused.  The file is checked before any reader opens it (`check_dem_file`): only a regular file (a FIFO is
refused, not waited on), and an ASCII grid's size must fit its header's cell count, so a 2 × 2 header before
gigabytes of bytes is refused at once.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import math
import os
import re
import stat
import warnings
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from affine import Affine
from pyproj import CRS
from pyproj.exceptions import CRSError

from ..core.plan_error import PlanError
from ..geo import safe_paths
from ..geo.crs import WGS84, parsed_crs, refuse_file_references, same_crs, transformer
from ..geo.gdal import OFFLINE_OPTIONS, local_path, one_line, quiet_gdal_logging
from ..geo.xml_gate import xml_text

MAX_DEM_CELLS = 25_000_000
"""The most cells the planner reads from one DEM (100 MB of float32 heights): of the window read."""
MAX_DECLARED_CELLS = 4 * 1024**3
"""The most cells a DEM file may declare (a window of it is read): more is a damaged or hostile header."""
MAX_HEADER_BYTES = 4096
MAX_CELL_TEXT = 64
"""The most bytes one height of an ASCII grid may take (``-1.2345678901234567e+308`` and its separator is 26)."""
MAX_PRJ_BYTES = 64 * 1024
MAX_VRT_BYTES = 16 * 1024 * 1024
NODATA_OUT = -9999.0
METRES_PER_DEGREE = 111_320.0
"""Metres in a degree of latitude (and of longitude at the equator), near enough for a cell's size."""
WINDOW_PAD_CELLS = 2
"""Cells read beyond the bounds asked for on every side (bilinear sampling at the bounds needs one)."""
# Drivers whose uncompressed data must fill the file: a header declaring more than the file holds is refused
# before GDAL reads it.
_RAW_DRIVERS = {"GTiff", "COG", "SRTMHGT", "EHdr", "ENVI", "HFA", "DTED"}


@dataclass(frozen=True)
class Dem:
    """Heights on a north-up grid in ``crs`` (see the module's docstring)."""

    heights_m: np.ndarray
    """(rows, columns) float32, NaN for NODATA."""
    x0: float
    y0: float
    dx: float
    dy: float
    crs: str
    """The DEM's CRS as pyproj takes it (``EPSG:4326``, WKT)."""
    path: str = ""
    notes: tuple[str, ...] = ()
    """What was assumed in reading (no .prj: WGS 84 degrees)."""
    whole_shape: tuple[int, int] | None = None
    """(rows, columns) of the file's whole grid when this is a window of it (`read_dem`'s ``under``)."""

    @property
    def shape(self) -> tuple[int, int]:
        return self.heights_m.shape  # type: ignore[return-value]

    @property
    def transform(self) -> Affine:
        """Pixel (column, row) corner to the DEM's CRS, as rasterio's datasets carry it."""
        return Affine(self.dx, 0.0, self.x0, 0.0, -self.dy, self.y0)

    @cached_property
    def parsed_crs(self) -> CRS:
        """``crs`` parsed once (`planner_gui.geo.crs.parsed_crs`)."""
        return parsed_crs(self.crs)

    @property
    def is_geographic(self) -> bool:
        return self.parsed_crs.is_geographic

    def cell_size_m(self) -> tuple[float, float]:
        """(east, north) size of a cell in metres.

        In degrees at the DEM's middle latitude (`METRES_PER_DEGREE` of latitude, × cos(latitude) of
        longitude); in a projected CRS through its axis unit (a US survey foot is 0.3048006 m).
        """
        crs = self.parsed_crs
        if crs.is_geographic:
            _xs, ys = self.centres()
            east = math.cos(math.radians(float(np.mean(ys))))
            return self.dx * METRES_PER_DEGREE * east, self.dy * METRES_PER_DEGREE
        unit = crs.axis_info[0].unit_conversion_factor if crs.axis_info else 1.0
        return self.dx * unit, self.dy * unit

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """x (columns,) and y (rows,) of the cell centres in the DEM's CRS."""
        rows, cols = self.shape
        return self.x0 + (np.arange(cols) + 0.5) * self.dx, self.y0 - (np.arange(rows) + 0.5) * self.dy

    def sample(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bilinear heights at points ``x, y`` of the DEM's CRS, and where they fall outside the DEM.

        Between the outer cell centres and the DEM's edge the edge cells' heights hold.  A NODATA cell
        among the four around a point makes its height NaN.

        Returns
        -------
        heights : float32 array, the points' shape, NaN outside and where NODATA reaches
        outside : bool array, True where the point is outside the DEM's extent
        """
        rows, cols = self.shape
        column = (np.asarray(x, dtype=float) - self.x0) / self.dx - 0.5
        row = (self.y0 - np.asarray(y, dtype=float)) / self.dy - 0.5
        with np.errstate(invalid="ignore"):  # NaN coordinates are outside
            outside = ~((np.abs(column - 0.5 * (cols - 1)) <= 0.5 * cols)
                        & (np.abs(row - 0.5 * (rows - 1)) <= 0.5 * rows))
        column = np.clip(np.nan_to_num(column), 0.0, cols - 1.0)
        row = np.clip(np.nan_to_num(row), 0.0, rows - 1.0)
        j0 = np.minimum(column.astype(np.int64), max(cols - 2, 0))
        i0 = np.minimum(row.astype(np.int64), max(rows - 2, 0))
        fx = (column - j0).astype(np.float32)
        fy = (row - i0).astype(np.float32)
        # The four neighbours by flat index: (i0, j0), one column east, one row south (a single column or
        # row: the same cell).
        z = self.heights_m.ravel()
        corner = i0 * cols
        corner += j0
        east, south = (1 if cols > 1 else 0), (cols if rows > 1 else 0)
        top = z[corner]
        top += (z[corner + east] - top) * fx
        corner += south
        bottom = z[corner]
        bottom += (z[corner + east] - bottom) * fx
        heights = top
        heights += (bottom - top) * fy
        # A zero weight times NaN is NaN: NODATA propagates to every point it touches.
        heights[outside] = np.nan
        return heights, outside

    def sample_in(self, crs: str, easting: np.ndarray, northing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`sample` at points given in another CRS (the planning CRS)."""
        x, y = self.from_crs(crs, easting, northing)
        return self.sample(x, y)

    def is_in(self, crs: str) -> bool:
        """Whether the DEM's grid is in ``crs`` (its points need no transformation)."""
        return _same_crs(crs, self.crs)

    def from_crs(self, crs: str, easting, northing):
        """Points of ``crs`` in the DEM's CRS (in degrees: longitudes on the DEM's side of the antimeridian,
        from its western edge eastward, so a grid from 179.6° to 180.4° holds the points at −179.8°)."""
        if _same_crs(crs, self.crs):
            return np.asarray(easting, dtype=float), np.asarray(northing, dtype=float)
        x, y = transformer(crs, self.crs).transform(easting, northing)
        if self.is_geographic:
            x = self.x0 + np.mod(np.asarray(x, dtype=float) - self.x0, 360.0)
        return x, y

    def to_crs(self, crs: str, x, y):
        """Points of the DEM's CRS in ``crs``."""
        if _same_crs(crs, self.crs):
            return np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        return transformer(self.crs, crs).transform(x, y)


def _same_crs(a: str, b: str) -> bool:
    return same_crs(a, b)


Bounds = tuple[str, np.ndarray, np.ndarray]
"""Where a windowed read must reach: a CRS and the x, y of points (a ring, densified) in it."""


def read_dem(path: str | os.PathLike[str], max_cells: int = MAX_DEM_CELLS, under: Bounds | None = None,
             factor: int = 1) -> Dem:
    """The DEM in ``path``: any single-band raster GDAL reads, or an ESRI ASCII grid (``.asc``).

    Parameters
    ----------
    path
        The file (a VRT mosaic names its tiles).
    max_cells : int
        The most cells read (of the window when ``under`` is given).
    under : (crs, x, y), optional
        Read only the window that holds these points (plus `WINDOW_PAD_CELLS` cells on every side), the
        rest of the grid is never read; None reads the whole grid.
    factor : int
        Read the heights averaged over ``factor`` × ``factor`` cells (GDAL's average resampling, from the
        file's own overviews where it has them): the DEM's overview, ``max_cells`` counted on it.

    Raises
    ------
    PlanError
        One line naming the file: missing, unreadable, truncated or damaged (GDAL's reason), more cells than
        ``max_cells`` or than the file can hold (refused before the heights are read), several bands, no CRS
        or one that is not geographic or projected, rotated, a window that misses the DEM.
    """
    path = local_path(path)
    check_dem_file(path)
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            if path.suffix.lower() == ".asc":
                dem = _nonfinite_as_nodata(_read_ascii(path, max_cells, under))
                return dem if factor <= 1 else _averaged(dem, factor)
            if path.suffix.lower() == ".vrt":
                _check_vrt(path)
            return _nonfinite_as_nodata(_read_gdal(path, max_cells, under, max(int(factor), 1)))
    except PlanError:
        raise
    except MemoryError:
        raise _error(path, "is too large for the memory available") from None
    except (OSError, ValueError, KeyError, IndexError, TypeError, EOFError) as error:
        raise _error(path, f"cannot be read as a DEM ({one_line(error)})") from None


_VRT_SOURCE = re.compile(rb"<SourceFilename[^>]*>\s*([^<]*)<", re.IGNORECASE)


def _check_vrt(path: Path) -> None:
    """A VRT (XML) names its tiles: no DTD or entity in any encoding (`xml_gate`), every tile a local file
    (never /vsi…, never a URL)."""
    data = safe_paths.read_capped(path, MAX_VRT_BYTES, "VRT")
    text = xml_text(data, safe_paths.shown(path), "VRT")
    for source in _VRT_SOURCE.findall(text.encode("utf-8")):
        name = source.decode("utf-8", "replace").strip()
        try:
            local_path(name)
        except PlanError:
            raise _error(path, f"names a tile that is not a local file ({name[:80]}): the planner reads local "
                               "files only") from None


def _error(path: Path, rule: str) -> PlanError:
    where = safe_paths.shown(path)
    return PlanError("", where, f"{where}: {rule}")


def check_dem_file(path: str | os.PathLike[str]) -> None:
    """Refuse, before any reader opens it, a DEM that is not a regular file (a FIFO would block the reader
    for ever), or whose ``.prj`` is not one.  Called ahead of any DEM reader, GDAL's included.

    Raises
    ------
    PlanError
        Naming the file: missing, a folder, a FIFO or a device, a path the system cannot take.
    """
    path = Path(path)
    info = safe_paths.file_status(path)
    if info is None:
        raise _error(path, "does not exist")
    if not stat.S_ISREG(info.st_mode):
        safe_paths.regular_file(path, "DEM")  # names what it is instead
    for prj in _prj_candidates(path):
        if safe_paths.exists(prj):
            safe_paths.regular_file(prj, ".prj")


def _prj_candidates(path: Path) -> tuple[Path, Path]:
    return path.with_suffix(".prj"), path.with_suffix(".PRJ")


def _nonfinite_as_nodata(dem: Dem) -> Dem:
    """``inf``, ``-inf`` and values beyond float32 (already ``inf`` after the cast) as NODATA, with a note."""
    heights = dem.heights_m
    infinite = np.isinf(heights)
    count = int(np.count_nonzero(infinite))
    if not count:
        return dem
    heights[infinite] = np.nan
    note = (f"{Path(dem.path).name}: {count:,} cells hold a height that is not a finite number (inf, or beyond "
            "±3.4e38): read as NODATA")
    return dataclasses.replace(dem, heights_m=heights, notes=dem.notes + (note,))




class DemTooLarge(PlanError):
    """The grid (or the window) asked for holds more cells than one read takes: evaluated by windows instead
    (`planner_gui.terrain.source`), or refused where a whole grid is needed."""


def _too_many(path: Path, rows: int, cols: int, cap: int, what: str = "declares") -> PlanError:
    where = safe_paths.shown(path)
    return DemTooLarge("", where, f"{where}: {what} {rows:,} × {cols:,} = {rows * cols:,} cells: more than the "
                                  f"{cap:,} the planner reads at once")


# -- any raster, through GDAL ------------------------------------------------------------------------------
def _averaged(dem: Dem, factor: int) -> Dem:
    from .overview import overview

    return overview(dem, factor)


def _read_gdal(path: Path, max_cells: int, under: Bounds | None, factor: int = 1) -> Dem:
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning, RasterioError
    from rasterio.windows import Window

    with quiet_gdal_logging(), rasterio.Env(**OFFLINE_OPTIONS), warnings.catch_warnings():
        # Said as a refusal below (no georeferencing), not as a warning.
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        try:
            dataset = rasterio.open(path)
        except RasterioError as error:
            raise _error(path, f"is not a raster GDAL reads ({_gdal_reason(error, path)})") from None
        with dataset:
            if dataset.count != 1:
                raise _error(path, f"holds {dataset.count} bands: a DEM has one band")
            if np.dtype(dataset.dtypes[0]).kind == "c":
                raise _error(path, f"holds complex numbers ({dataset.dtypes[0]}): a DEM's heights are real numbers")
            rows, cols = dataset.height, dataset.width
            if rows * cols > MAX_DECLARED_CELLS:
                raise _error(path, f"declares {rows:,} × {cols:,} = {rows * cols:,} cells: more than the "
                                   f"{MAX_DECLARED_CELLS:,} any DEM of the Earth needs; the header is damaged")
            _check_size_against_file(path, dataset)
            transform = dataset.transform
            if transform.b != 0 or transform.d != 0:
                raise _error(path, "is rotated or sheared (its geotransform is not north-up): re-save it north-up, "
                                   "e.g. gdalwarp")
            if transform.a <= 0 or transform.e == 0 or transform.is_identity:
                raise _error(path, "has no georeferencing (no geotransform): it is not a geographic raster")
            crs = _gdal_crs(path, dataset)
            x0, top, dx, dy = transform.c, transform.f, transform.a, abs(transform.e)
            _check_extent(path, x0, top if transform.e < 0 else top + rows * dy, dx, dy, rows, cols)
            south_up = transform.e > 0
            probe = Dem(np.zeros((rows, cols), dtype=np.float32)[:0, :0], x0, top, dx, dy, crs, str(path))
            window = Window(0, 0, cols, rows)
            if under is not None:
                window = _window_under(path, probe, rows, cols, under, south_up)
            shape = (-(-int(window.height) // factor), -(-int(window.width) // factor))
            if shape[0] * shape[1] > max_cells:
                raise _too_many(path, shape[0], shape[1], max_cells,
                                "declares" if under is None and factor == 1 else "needs a window of")
            try:
                if factor > 1:  # whole k × k blocks; where the last reach past the grid, averaged here
                    from rasterio.enums import Resampling

                    window = Window(window.col_off, window.row_off, shape[1] * factor, shape[0] * factor)
                    data = dataset.read(1, window=window, out_shape=shape, resampling=Resampling.average,
                                        boundless=False) if _inside(window, rows, cols) else \
                        _boundless_average(dataset, window, shape)
                else:
                    data = dataset.read(1, window=window)
            except RasterioError as error:
                raise _error(path, f"cannot be read: the file is truncated or damaged ({_gdal_reason(error, path)})") \
                    from None
            nodata = _tiff_nodata(path, dataset)
            scale, offset = dataset.scales[0], dataset.offsets[0]
    heights = data.astype(np.float32)
    notes: tuple[str, ...] = ()
    if nodata is not None and data.dtype.kind in "ui" and not (
            np.iinfo(data.dtype).min <= nodata <= np.iinfo(data.dtype).max):
        notes = (f"{path.name}: its NODATA value {nodata:g} cannot occur in {data.dtype} heights: no cell is "
                 "NODATA",)
    elif nodata is not None:
        heights[np.isnan(heights) if math.isnan(nodata) else data == nodata] = np.nan
    if (scale, offset) != (1.0, 0.0):
        heights = heights * np.float32(scale) + np.float32(offset)
    if south_up:  # row 0 in the south: flipped, so row 0 is the northern edge as everywhere else
        heights = heights[::-1].copy()
        top = top + rows * transform.e
        row_top = rows - (window.row_off + window.height)
    else:
        row_top = window.row_off
    if factor > 1:
        notes = notes + (f"overview: {factor} × {factor} cells averaged",)
    return Dem(heights, x0 + window.col_off * dx, top - row_top * dy, dx * factor, dy * factor, crs, str(path),
               notes, whole_shape=None if under is None and factor == 1 else (rows, cols))


def _inside(window, rows: int, cols: int) -> bool:
    return window.col_off + window.width <= cols and window.row_off + window.height <= rows


def _boundless_average(dataset, window, shape: tuple[int, int]):
    """The average of k × k blocks where the last blocks reach past the grid: the grid's cells read and
    averaged here (GDAL's boundless read would count the fill as heights)."""
    from rasterio.windows import Window

    from .overview import block_means

    rows, cols = dataset.height, dataset.width
    inner = Window(window.col_off, window.row_off, min(window.width, cols - window.col_off),
                   min(window.height, rows - window.row_off))
    data = dataset.read(1, window=inner, masked=True).astype(np.float64).filled(np.nan)
    return block_means(data, int(window.height) // shape[0])


@contextlib.contextmanager
def _quiet_tifffile():
    """tifffile logs what it finds odd (a lying strip count, a NODATA tag that is no number) on stderr; every
    such file is refused or read here with its own one-line message, so its log is not wanted."""
    logger = logging.getLogger("tifffile")
    before = logger.disabled
    logger.disabled = True
    try:
        yield
    finally:
        logger.disabled = before


def _tiff_nodata(path: Path, dataset) -> float | None:
    """The NODATA value, from a GeoTIFF's GDAL_NODATA tag as the file writes it: GDAL reads ``abc`` as 0 and
    drops a value its type cannot hold (``-9999`` for uint16) without a word; both are said here."""
    if dataset.driver not in ("GTiff", "COG"):
        return dataset.nodata
    try:
        import tifffile

        with _quiet_tifffile(), tifffile.TiffFile(path) as tiff:
            tag = tiff.pages[0].tags.get(42113)  # GDAL_NODATA
            raw = None if tag is None else str(tag.value).strip("\x00 ")
    except Exception:  # noqa: BLE001 - GDAL read it: its own value stands
        return dataset.nodata
    if raw is None:
        return dataset.nodata
    try:
        return float(raw)
    except ValueError:
        raise _error(path, f"has a NODATA value {raw!r} that is not a number") from None


def _gdal_reason(error: BaseException, path: Path) -> str:
    """GDAL's message without the file's name (the message names it first)."""
    text = one_line(error)
    for name in (str(path), path.name):
        text = text.replace(f"{name}: ", "").replace(f"'{name}' ", "")
    return text


def _check_size_against_file(path: Path, dataset) -> None:
    """An uncompressed raster's cells must fit in its file: a header that declares more is refused before
    GDAL reads (or maps) anything beyond the end."""
    if dataset.driver not in _RAW_DRIVERS or dataset.compression is not None:
        return
    if dataset.driver in ("GTiff", "COG") and dataset.tags(ns="IMAGE_STRUCTURE").get("SPARSE_OK"):
        return
    needed = dataset.height * dataset.width * np.dtype(dataset.dtypes[0]).itemsize
    size = sum(os.path.getsize(f) for f in dataset.files if os.path.isfile(f))
    if size < needed:
        raise _error(path, f"declares {dataset.height:,} × {dataset.width:,} {dataset.dtypes[0]} cells "
                           f"({needed:,} bytes) but holds {size:,} bytes: the file is truncated or damaged")


def _gdal_crs(path: Path, dataset) -> str:
    """The dataset's CRS as text: ``EPSG:n`` where it is exactly that code, its WKT otherwise (a user-defined
    projection stays what the file says)."""
    if dataset.crs is None:
        raise _error(path, "has no coordinate reference system: give it one, e.g. gdal_translate -a_srs EPSG:32617")
    wkt = dataset.crs.to_wkt()
    try:
        crs = parsed_crs(wkt)
    except CRSError as error:
        raise _error(path, f"has a CRS pyproj cannot read ({one_line(error)})") from None
    if not (crs.is_geographic or crs.is_projected):
        raise _error(path, f"has a CRS that is neither geographic nor projected ({crs.type_name} "
                           f"{crs.name!r}): give it its real CRS, e.g. gdal_translate -a_srs EPSG:4326")
    return _crs_name(crs, wkt)


def _crs_name(crs: CRS, wkt: str) -> str:
    code = crs.to_epsg(min_confidence=100)
    if code is None and crs.is_geographic:
        code = 4326 if crs.equals(parsed_crs(WGS84), ignore_axis_order=True) else None
    if code is not None and crs.equals(parsed_crs(f"EPSG:{code}"), ignore_axis_order=True):
        return f"EPSG:{code}"
    return wkt


def _window_under(path: Path, dem: Dem, rows: int, cols: int, under: Bounds, south_up: bool):
    """The pixel window (of the file) that holds ``under``'s points, padded, clipped to the grid."""
    from rasterio.windows import Window

    crs, x, y = under
    gx, gy = dem.from_crs(crs, np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    gx, gy = np.asarray(gx, dtype=float), np.asarray(gy, dtype=float)
    finite = np.isfinite(gx) & np.isfinite(gy)
    if not finite.any():
        raise _error(path, "does not reach the block: its points cannot be put in the DEM's CRS")
    columns = (gx[finite] - dem.x0) / dem.dx
    north_rows = (dem.y0 - gy[finite]) / dem.dy
    if south_up:  # the file's rows count from the south: y0 is its southern edge here
        north_rows = (gy[finite] - dem.y0) / dem.dy
    c0 = max(int(math.floor(columns.min())) - WINDOW_PAD_CELLS, 0)
    c1 = min(int(math.ceil(columns.max())) + WINDOW_PAD_CELLS, cols)
    r0 = max(int(math.floor(north_rows.min())) - WINDOW_PAD_CELLS, 0)
    r1 = min(int(math.ceil(north_rows.max())) + WINDOW_PAD_CELLS, rows)
    if c1 <= c0 or r1 <= r0:
        raise _error(path, "lies wholly outside the block and its lines' swaths: use a DEM that covers them")
    return Window(c0, r0, c1 - c0, r1 - r0)


# -- ESRI ASCII grid ---------------------------------------------------------------------------------------
_HEADER_KEYS = ("ncols", "nrows", "xllcorner", "xllcenter", "yllcorner", "yllcenter", "cellsize", "dx", "dy",
                "nodata_value")


def _read_ascii(path: Path, max_cells: int, under: Bounds | None = None) -> Dem:
    with open(path, "rb") as stream:
        head = stream.read(MAX_HEADER_BYTES)
        header, offset = _ascii_header(path, head)
        cols, rows = int(header["ncols"]), int(header["nrows"])
        if cols * rows > max_cells:  # no index to read a window by: read whole, so refused (not DemTooLarge)
            raise _error(path, f"declares {rows:,} × {cols:,} = {rows * cols:,} cells: more than the {max_cells:,} "
                               "the planner reads at once, and an ASCII grid can only be read whole; convert it to "
                               "a GeoTIFF (gdal_translate -co COMPRESS=DEFLATE -co TILED=YES DEM.asc DEM.tif), "
                               "which is read by windows")
        # Every height takes at least a byte: a header that declares more than the file holds is refused
        # unread (a short file is counted below, in words).
        size = os.fstat(stream.fileno()).st_size
        if size - offset < rows * cols:
            raise _error(path, f"declares {rows:,} × {cols:,} = {rows * cols:,} heights but the file is too short "
                               "to hold them: the file is truncated or damaged")
        body = check_ascii_size(path, size - offset, rows, cols)
        stream.seek(offset)
        text = stream.read(body + 1)
    try:
        values = np.array(text.split(), dtype=np.float64)
    except ValueError:
        raise _error(path, "holds something other than numbers after its header") from None
    if values.size != rows * cols:
        raise _error(path, f"holds {values.size:,} heights, its header declares {rows:,} × {cols:,} = "
                           f"{rows * cols:,}: the file is truncated or damaged")
    heights = values.reshape(rows, cols).astype(np.float32)
    if "nodata_value" in header:
        heights[values.reshape(rows, cols) == header["nodata_value"]] = np.nan
    dx = header.get("cellsize", header.get("dx"))
    dy = header.get("cellsize", header.get("dy"))
    if dx is None or dy is None or not (dx > 0 and dy > 0 and math.isfinite(dx) and math.isfinite(dy)):
        raise _error(path, "needs a positive cellsize (or dx and dy), a finite number, in its header")
    x0 = header["xllcorner"] if "xllcorner" in header else header.get("xllcenter", math.nan) - dx / 2
    y_low = header["yllcorner"] if "yllcorner" in header else header.get("yllcenter", math.nan) - dy / 2
    if not (math.isfinite(x0) and math.isfinite(y_low)):
        raise _error(path, "needs xllcorner (or xllcenter) and yllcorner (or yllcenter) in its header")
    _check_extent(path, x0, y_low + rows * dy, dx, dy, rows, cols)
    prj = _sidecar(path, ".prj")
    notes: tuple[str, ...] = ()
    if prj is not None:
        crs = _crs_from_prj(prj, path)
    else:
        crs = WGS84
        notes = (f"{path.name} has no .prj beside it: its coordinates are taken as WGS 84 longitude and "
                 "latitude in degrees",)
    dem = Dem(heights, float(x0), float(y_low + rows * dy), float(dx), float(dy), crs, str(path), notes)
    # Counted over the whole grid (it is read whole): a cell of inf outside the window is still noted.
    dem = _nonfinite_as_nodata(dem)
    return dem if under is None else _cropped(path, dem, under)


MAX_COORDINATE = 1e10
"""The largest easting, northing or degree a DEM's grid may reach (any CRS on the Earth stays far below)."""


def _check_extent(path: Path, x0: float, y0: float, dx: float, dy: float, rows: int, cols: int) -> None:
    """Refuse a grid whose corners are beyond any coordinate on the Earth (``xllcorner 1e308``), before the
    arithmetic on them overflows."""
    corners = (x0, y0, x0 + cols * dx, y0 - rows * dy)
    if not all(math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in corners):
        far = max(corners, key=lambda v: abs(v) if math.isfinite(v) else math.inf)
        raise _error(path, f"places its grid at {far:g}: beyond any coordinate of a CRS on the Earth "
                           f"(at most ±{MAX_COORDINATE:g}); the header or georeferencing is wrong")


def check_ascii_size(path: Path, body_bytes: int, rows: int, cols: int) -> int:
    """Refuse an ASCII grid with more bytes after its header than ``rows × cols`` heights can take
    (`MAX_CELL_TEXT` each), before reading them (too few is found when they are counted).

    Returns the most bytes to read.
    """
    cells = rows * cols
    most = cells * MAX_CELL_TEXT + MAX_HEADER_BYTES
    if body_bytes > most:
        raise _error(path, f"holds {body_bytes:,} bytes after its header: more than {rows:,} × {cols:,} = "
                           f"{cells:,} heights take; the header's size is wrong or the file is damaged")
    return body_bytes


def _cropped(path: Path, dem: Dem, under: Bounds) -> Dem:
    """``dem`` cut to the window that holds ``under``'s points (an ASCII grid is read whole: it has no index)."""
    rows, cols = dem.shape
    window = _window_under(path, dem, rows, cols, under, False)
    part = dem.heights_m[window.row_off:window.row_off + window.height, window.col_off:window.col_off + window.width]
    return Dem(part.copy(), dem.x0 + window.col_off * dem.dx, dem.y0 - window.row_off * dem.dy, dem.dx, dem.dy,
               dem.crs, dem.path, dem.notes, whole_shape=(rows, cols))


def _sidecar(path: Path, suffix: str) -> Path | None:
    """The file beside ``path`` with ``suffix`` in any case (``.prj``, ``.PRJ``, ``.Prj``), or None."""
    exact = path.with_suffix(suffix)
    if safe_paths.exists(exact):
        return exact
    try:
        for candidate in path.parent.iterdir():
            if candidate.stem == path.stem and candidate.suffix.lower() == suffix and candidate.is_file():
                return candidate
    except OSError:
        return None
    return None


def _ascii_header(path: Path, head: bytes) -> tuple[dict[str, float], int]:
    header: dict[str, float] = {}
    offset = 0
    for raw in head.splitlines(keepends=True):
        words = raw.split()
        if not words:
            offset += len(raw)
            continue
        key = words[0].decode("ascii", "replace").lower()
        if key not in _HEADER_KEYS:
            break
        if len(words) != 2:
            raise _error(path, f"header line {raw.decode('ascii', 'replace').strip()!r} must be a key and a number")
        try:
            header[key] = float(words[1])
        except ValueError:
            raise _error(path, f"header {key} = {words[1].decode('ascii', 'replace')!r} is not a number") from None
        offset += len(raw)
    for key in ("ncols", "nrows"):
        value = header.get(key)
        if value is None:
            raise _error(path, f"is not an ESRI ASCII grid: its header has no {key}")
        if not (value >= 1 and float(value).is_integer()):
            raise _error(path, f"header {key} = {value:g} must be a whole number of at least 1")
    return header, offset


def _crs_from_prj(prj: Path, grid: Path) -> str:
    """The CRS of a grid's ``.prj``: WKT as pyproj reads it, or what GDAL makes of it (an old ArcInfo
    ``Projection UTM / Zone 16`` .prj)."""
    text = safe_paths.read_capped(prj, MAX_PRJ_BYTES, ".prj").decode("utf-8", errors="replace").strip()
    refuse_file_references(text, safe_paths.shown(prj))  # before pyproj or GDAL opens what it names
    try:
        parsed_crs(text)
        return text
    except CRSError as error:
        reason = one_line(error)
    import rasterio
    from rasterio.errors import RasterioError

    try:
        with quiet_gdal_logging(), rasterio.Env(**OFFLINE_OPTIONS), rasterio.open(grid) as dataset:
            crs = dataset.crs
        if crs is not None:
            return _crs_name(parsed_crs(crs.to_wkt()), crs.to_wkt())
    except (RasterioError, CRSError, OSError) as error:
        reason = one_line(error)
    raise _error(prj, f"cannot be read as a coordinate reference system ({reason})")


# -- writing -----------------------------------------------------------------------------------------------
GRID_FORMATS = (".asc", ".tif", ".tiff")
"""The grids `grid_files` writes: ESRI ASCII (with a .prj) or GeoTIFF (Deflate, tiled)."""


def window_of(inside: np.ndarray) -> tuple[slice, slice]:
    """The rows and columns of the smallest window that holds every True cell of ``inside`` (all of it when
    none is)."""
    rows, cols = np.flatnonzero(inside.any(axis=1)), np.flatnonzero(inside.any(axis=0))
    if rows.size == 0:
        return slice(0, inside.shape[0]), slice(0, inside.shape[1])
    return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)


def cropped(dem: Dem, window: tuple[slice, slice]) -> Dem:
    """``dem`` cut to ``window`` (rows, columns): the same grid, its corner moved."""
    rows, cols = window
    return Dem(dem.heights_m[rows, cols], dem.x0 + cols.start * dem.dx, dem.y0 - rows.start * dem.dy, dem.dx, dem.dy,
               dem.crs, dem.path, dem.notes)


def grid_files(path: Path, values: np.ndarray, dem: Dem, nodata: float, decimals: int) -> dict[Path, bytes]:
    """The files of one grid of ``values`` on ``dem``'s grid, by ``path``'s extension (`GRID_FORMATS`): an ASCII
    grid and its ``.prj``, or one GeoTIFF (float32, or uint8 with ``decimals`` 0 and values 0–255)."""
    if path.suffix.lower() == ".asc":
        return {path: ascii_grid_bytes(values, dem, nodata, decimals),
                path.with_suffix(".prj"): prj_text(dem).encode("utf-8")}
    return {path: geotiff_bytes(values, dem, nodata, decimals)}


def geotiff_bytes(values: np.ndarray, dem: Dem, nodata: float, decimals: int) -> bytes:
    """A GeoTIFF (Deflate, tiled 256 × 256, GDAL's own writing) of ``values`` (NaN → ``nodata``) on ``dem``'s
    grid and CRS; whole numbers (``decimals`` 0: mask codes) as Int16, the rest Float32."""
    import rasterio
    from rasterio.io import MemoryFile

    filled = geotiff_values(values, nodata, decimals)
    with quiet_gdal_logging(), rasterio.Env(**OFFLINE_OPTIONS), MemoryFile() as memory:
        with memory.open(**geotiff_profile(dem, filled.shape, nodata, decimals)) as dataset:
            dataset.write(filled, 1)
        return bytes(memory.read())


def geotiff_values(values: np.ndarray, nodata: float, decimals: int) -> np.ndarray:
    """``values`` as `geotiff_bytes` stores them: NaN → ``nodata``; whole numbers (``decimals`` 0) rounded
    (not cut) to Int16, the rest Float32 as computed (the ASCII grid prints them to ``decimals``)."""
    dtype = "int16" if decimals == 0 else "float32"
    return np.where(np.isfinite(values), values if decimals else np.round(values), nodata).astype(dtype)


def geotiff_profile(dem: Dem, shape: tuple[int, int], nodata: float, decimals: int) -> dict:
    """rasterio's profile of `geotiff_bytes`'s GeoTIFF of ``shape`` cells from ``dem``'s corner (Deflate,
    tiled 256 × 256): also that of a grid written window by window (`planner_gui.terrain.windows`)."""
    rows, cols = shape
    return {"driver": "GTiff", "height": rows, "width": cols, "count": 1,
            "dtype": "int16" if decimals == 0 else "float32", "crs": _rasterio_crs(dem), "transform": dem.transform,
            "nodata": nodata, "compress": "deflate", "tiled": True, "blockxsize": 256, "blockysize": 256,
            "predictor": 2 if decimals == 0 else 3}


def _rasterio_crs(dem: Dem):
    from rasterio.crs import CRS as RasterioCRS

    return RasterioCRS.from_wkt(dem.parsed_crs.to_wkt())


def ascii_grid_bytes(values: np.ndarray, dem: Dem, nodata: float, decimals: int) -> bytes:
    """An ESRI ASCII grid of ``values`` (the DEM's shape, NaN → ``nodata``) on the DEM's grid."""
    return (ascii_grid_header(dem, values.shape, nodata) + ascii_grid_rows(values, nodata, decimals)).encode("ascii")


def ascii_grid_header(dem: Dem, shape: tuple[int, int], nodata: float) -> str:
    """The header of an ESRI ASCII grid of ``shape`` cells from ``dem``'s corner."""
    rows, cols = shape
    return (f"ncols {cols}\nnrows {rows}\nxllcorner {dem.x0!r}\nyllcorner {dem.y0 - rows * dem.dy!r}\n"
            + (f"cellsize {dem.dx!r}\n" if dem.dx == dem.dy else f"dx {dem.dx!r}\ndy {dem.dy!r}\n")
            + f"NODATA_value {nodata:g}\n")


def ascii_grid_rows(values: np.ndarray, nodata: float, decimals: int) -> str:
    """Rows of an ESRI ASCII grid's body (NaN → ``nodata``), each ending in a newline."""
    filled = np.where(np.isfinite(values), values, nodata)
    return "".join(" ".join(row) + "\n" for row in np.char.mod(f"%.{decimals}f", filled))


def prj_text(dem: Dem) -> str:
    """The WKT (ESRI flavour) of the DEM's CRS for a ``.prj``."""
    crs = CRS.from_user_input(dem.crs)
    try:
        return crs.to_wkt("WKT1_ESRI")
    except CRSError:
        return crs.to_wkt()


def window_under(dem: Dem, under: Bounds) -> Dem:
    """``dem`` (held in memory) cut to the window that holds ``under``'s points, as `read_dem` with ``under``
    reads it from a file."""
    return _cropped(Path(dem.path or "DEM"), dem, under)
