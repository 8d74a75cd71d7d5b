"""Terrain at any size (SPEC §19, issue 22): time and peak memory of `planner-gui terrain -o` against cells.

Run:  python benchmarks/terrain_size.py [--sizes 1201 3601 7201 20000] [--schedulers none threads local:2]
                                        [--commands terrain evaluate]

For each size N a synthetic N × N DEM (relief of sines and ridges, 0–900 m, on 30 m cells in UTM 16N (20 m over 10,000²), a tiled
Deflate GeoTIFF written strip by strip; 20,000² as a VRT of four tiles) is put under a block that fills it but
for its lines' swaths; the command runs in its own process (`--scheduler`, default none: the windows one
after another; ``threads``; ``local:N``, a dask.distributed LocalCluster) and writes the σz and mask grids
as GeoTIFFs.  Printed: the block's cells, the wall time, its
ratio to the smallest size's and the ratio of time per cell (1.00 is linear), and the process's peak
resident memory (ru_maxrss, everything the process holds: Python, numpy, GDAL's cache) against the 1 GB of
SPEC §19.  ``--commands evaluate`` runs ``planner-gui evaluate --json`` as well: the route of the app's table
and Terrain tab, the workbook and the proposal (the figures by windows, the map sampled to 4 M cells).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from planner_gui.geo.crs import to_wgs84  # noqa: E402
from planner_gui.resources import resources_dir  # noqa: E402

CELL = 30.0
BIG_CELL = 20.0
"""The cell of a DEM over 10,000² (20,000 × 30 m would be wider than a UTM zone)."""
CRS = "EPSG:32616"
EAST0, NORTH0 = 300_000.0, 3_900_000.0
MARGIN_ACROSS, MARGIN_ALONG = 8_000.0, 600.0
"""Beyond the block: the lines' near range and swath (2 + 5 km) across, their ends along."""


def cell_of(size: int) -> float:
    return BIG_CELL if size > 10_000 else CELL


def write_tile(path: Path, rows: int, cols: int, row0: int, col0: int, cell: float = CELL) -> None:
    import rasterio
    from affine import Affine
    from rasterio.windows import Window

    profile = {"driver": "GTiff", "height": rows, "width": cols, "count": 1, "dtype": "int16", "crs": CRS,
               "transform": Affine(cell, 0.0, EAST0 + col0 * cell, 0.0, -cell, NORTH0 - row0 * cell),
               "compress": "deflate", "tiled": True, "blockxsize": 256, "blockysize": 256, "BIGTIFF": "IF_SAFER"}
    with rasterio.open(path, "w", **profile) as out:
        x = (col0 + np.arange(cols)) * cell
        for top in range(0, rows, 1024):
            y = (row0 + np.arange(top, min(top + 1024, rows))) * cell
            z = (450 + 250 * np.sin(y[:, None] / 2300.0) * np.cos(x[None, :] / 3100.0)
                 + 200 * np.abs(np.sin((x[None, :] + 0.4 * y[:, None]) / 1700.0)))
            out.write(z.astype(np.int16), 1, window=Window(0, top, cols, y.size))


def make_dem(folder: Path, size: int) -> Path:
    if size <= 10_000:
        path = folder / f"dem{size}.tif"
        write_tile(path, size, size, 0, 0)
        return path
    half = size // 2
    tiles = []
    for i, (rows, row0) in enumerate(((half, 0), (size - half, half))):
        for j, (cols, col0) in enumerate(((half, 0), (size - half, half))):
            tile = folder / f"dem{size}_{i}{j}.tif"
            write_tile(tile, rows, cols, row0, col0, cell_of(size))
            tiles.append(str(tile))
    path = folder / f"dem{size}.vrt"
    _build_vrt(path, tiles, cell_of(size))
    return path


def _build_vrt(path: Path, tiles: list[str], cell: float) -> None:
    """A VRT mosaic of the tiles (gdalbuildvrt when installed; else written here: same-grid tiles)."""
    import shutil

    if shutil.which("gdalbuildvrt"):
        subprocess.run(["gdalbuildvrt", "-q", str(path), *tiles], check=True)
        return
    import rasterio

    sources, width, height = [], 0, 0
    with rasterio.open(tiles[0]) as first:
        crs_wkt, x0, y0 = first.crs.to_wkt(), first.transform.c, first.transform.f
    for tile in tiles:
        with rasterio.open(tile) as t:
            col, row = round((t.transform.c - x0) / cell), round((y0 - t.transform.f) / cell)
            width, height = max(width, col + t.width), max(height, row + t.height)
            sources.append(f"""    <SimpleSource><SourceFilename relativeToVRT="0">{tile}</SourceFilename>
      <SourceBand>1</SourceBand><SrcRect xOff="0" yOff="0" xSize="{t.width}" ySize="{t.height}"/>
      <DstRect xOff="{col}" yOff="{row}" xSize="{t.width}" ySize="{t.height}"/></SimpleSource>""")
    path.write_text(f"""<VRTDataset rasterXSize="{width}" rasterYSize="{height}">
  <SRS>{crs_wkt.replace('&', '&amp;').replace('<', '&lt;').replace('"', '&quot;')}</SRS>
  <GeoTransform>{x0}, {cell}, 0, {y0}, 0, -{cell}</GeoTransform>
  <VRTRasterBand dataType="Int16" band="1">
{chr(10).join(sources)}
  </VRTRasterBand>
</VRTDataset>
""")


def make_project(folder: Path, size: int, dem: Path) -> Path:
    data = json.loads((resources_dir() / "examples" / "terrain-jacksboro.json").read_text())
    extent = size * cell_of(size)
    e0, e1 = EAST0 + MARGIN_ACROSS, EAST0 + extent - MARGIN_ACROSS
    n0, n1 = NORTH0 - extent + MARGIN_ALONG, NORTH0 - MARGIN_ALONG
    lon, lat = to_wgs84(CRS, np.array([e0, e1, e1, e0]), np.array([n0, n0, n1, n1]))
    data["project"]["block"] = {"polygon": [[float(a), float(b)] for a, b in zip(lon, lat)], "heading_deg": 0.0,
                                "crs": CRS, "terrain": {"path": str(dem)}}
    data["scenarios"] = data["scenarios"][:1]
    path = folder / f"project{size}.json"
    path.write_text(json.dumps(data))
    return path


def run(project: Path, folder: Path, scheduler: str, verb: str = "terrain") -> tuple[float, float, str]:
    """(seconds, peak resident MB, the command's line) of one `planner-gui terrain` (or ``evaluate --json``,
    its scheduler ignored) in its own process."""
    command = [sys.executable, "-m", "planner_gui", "terrain", str(project), "-o", str(folder / "sigma.tif"),
               "--mask", str(folder / "mask.tif"), "--scheduler", scheduler]
    if verb == "evaluate":
        command = [sys.executable, "-m", "planner_gui", "evaluate", str(project), "--json"]
    started = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _pid, status, usage = os.wait4(child.pid, 0)
    seconds = time.perf_counter() - started
    out, err = child.stdout.read(), child.stderr.read()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(command)} failed: {err}")
    if verb == "evaluate":
        out = f"evaluated: {json.loads(out)['scenarios'][0]['terrain']['cells']:,} cells of the block"
    return seconds, usage.ru_maxrss / 1024.0, out.strip()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1201, 3601, 7201])
    parser.add_argument("--schedulers", nargs="+", default=["none"],
                        help="each size run on each: none, threads, an address, or local:N (a dask.distributed "
                             "LocalCluster of N one-thread worker processes started here)")
    parser.add_argument("--commands", nargs="+", default=["terrain"], choices=["terrain", "evaluate"],
                        help="terrain -o (the grids written) and/or evaluate --json (the figures, as the app)")
    parser.add_argument("--folder", type=Path, default=None, help="where the DEMs are made (default: a temporary one)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(dir=args.folder) as scratch:
        folder = Path(scratch)
        rows = []
        for size in args.sizes:
            made = time.perf_counter()
            dem = make_dem(folder, size)
            project = make_project(folder, size, dem)
            print(f"  {size}²: DEM made in {time.perf_counter() - made:.0f} s", flush=True)
            runs = [("terrain", s) for s in args.schedulers if "terrain" in args.commands]
            runs += [("evaluate", "none")] if "evaluate" in args.commands else []
            for verb, scheduler in runs:
                seconds, peak, said = run_on(project, folder, scheduler, verb)
                cells = int(said.split(": ", 1)[1].split(" cells", 1)[0].replace(",", ""))
                rows.append((size, f"{verb} {scheduler}" if verb == "terrain" else verb, cells, seconds, peak))
                print(f"  {size}², {rows[-1][1]}: {cells:,} cells of the block, {seconds:.1f} s, peak {peak:,.0f} MB",
                      flush=True)
            for stale in folder.glob(f"dem{size}*"):
                stale.unlink()
    base_cells, base_seconds = rows[0][2], rows[0][3]
    print(f"\nplanner-gui terrain -o (GeoTIFF σz and mask) and evaluate --json, {os.cpu_count()} CPUs; ratios to "
          "the first row")
    print("| DEM | command, scheduler | cells in the block | time (s) | time ratio | time per cell, ratio | peak memory (MB) |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for size, scheduler, cells, seconds, peak in rows:
        print(f"| {size:,} × {size:,} | {scheduler} | {cells:,} | {seconds:.1f} | {seconds / base_seconds:.1f} | "
              f"{(seconds / cells) / (base_seconds / base_cells):.2f} | {peak:,.0f} |")


def run_on(project: Path, folder: Path, scheduler: str, verb: str = "terrain") -> tuple[float, float, str]:
    """`run`, with ``local:N`` a LocalCluster started for the run (its workers' memory is not the command's:
    the peak is the command's process only)."""
    if not scheduler.startswith("local:"):
        return run(project, folder, scheduler, verb)
    from distributed import LocalCluster

    with LocalCluster(n_workers=int(scheduler.split(":", 1)[1]), threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=40) as cluster:
        return run(project, folder, cluster.scheduler_address)


if __name__ == "__main__":
    main()
