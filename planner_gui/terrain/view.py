"""What the terrain map draws, prepared without Qt: a hillshade with σz over it, the masks, the requirement
contour, the lines, and the read-out under the mouse."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.contour import contour_segments
from ..geo.crs import WGS84
from .evaluate import MASK_WORDS, OUTSIDE, SHADOW, LAYOVER, SHADOW_AND_LAYOVER, NO_STEREO, TerrainResult

# The masks' colours (RGB): shadow near-black (a blue read as viridis' low σz), layover orange, both
# magenta, no stereo grey.
MASK_COLORS: dict[int, tuple[int, int, int]] = {
    SHADOW: (25, 25, 25), LAYOVER: (240, 140, 20), SHADOW_AND_LAYOVER: (200, 40, 160), NO_STEREO: (150, 150, 150),
}
# viridis at five stops, for σz (matplotlib's values).
_VIRIDIS = np.array([(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)], dtype=float)


@dataclass(frozen=True)
class TerrainViewData:
    """One scenario's terrain map: an RGBA picture on the DEM's grid and what goes over it."""

    rgba: np.ndarray
    """(rows, cols, 4) uint8, row 0 the DEM's northern row (draw it top down)."""
    rect: tuple[float, float, float, float]
    """x, y (south-west corner), width, height of the picture in the DEM's CRS."""
    aspect: float
    """y units per x unit on screen (1/cos(latitude) for a DEM in degrees, else 1)."""
    levels: tuple[float, float]
    """σz (m) at the two ends of the colour scale."""
    contour: tuple[np.ndarray, np.ndarray]
    """The requirement contour's segments in the DEM's CRS, NaN between segments."""
    lines: tuple[tuple[int, np.ndarray, np.ndarray], ...]
    """(number, x, y) of each line's imaged segment in the DEM's CRS."""
    result: TerrainResult
    required_m: float
    geographic: bool

    def describe(self, x: float, y: float) -> str:
        """Position, height, σz with each source's share, the mask reason and the local incidence angle
        from each line of the cell's pairs, at a point of the DEM's CRS."""
        dem = self.result.dem
        rows, cols = dem.shape
        j = int(math.floor((x - dem.x0) / dem.dx))
        i = int(math.floor((dem.y0 - y) / dem.dy))
        if not (0 <= i < rows and 0 <= j < cols):
            return ""
        lon, lat = (x, y) if self.geographic else dem.to_crs(WGS84, x, y)
        z = float(dem.heights_m[i, j])
        parts = [f"{float(lat):.5f}°, {float(lon):.5f}°", "height —" if math.isnan(z) else f"height {z:,.0f} m"]
        code = int(self.result.mask[i, j])
        if code == OUTSIDE:
            return "   ".join(parts + ["outside the block"])
        sigma = float(self.result.sigma_z_m[i, j])
        k = self.result.cell_of(i, j)
        if math.isfinite(sigma):
            parts.append(f"σz {sigma:.2f} m")
            variances = {s: float(v[k]) for s, v in self.result.variances.items()}
            total = sum(variances.values())
            if total > 0:
                parts.append(", ".join(f"{s} {v / total:.0%}" for s, v in variances.items() if v > 0))
        parts.append(MASK_WORDS[code])
        incidence = [f"line {number} {angle:.0f}°" for number, angle in self.result.incidence_deg(k)
                     if math.isfinite(angle)]
        if incidence:
            parts.append("local incidence " + ", ".join(incidence))
        return "   ".join(parts)


def terrain_view_data(result: TerrainResult, required_m: float, block_frame) -> TerrainViewData:
    """The picture and overlays of ``result`` (``block_frame``: the located block's `BlockFrame`)."""
    dem = result.dem
    rows, cols = dem.shape
    geographic = dem.is_geographic
    xs, ys = dem.centres()
    dx_m, dy_m = dem.cell_size_m()
    shade = hillshade(dem.heights_m, dx_m, dy_m)
    rgb = np.repeat((shade * 255.0)[:, :, None], 3, axis=2)
    sigma = result.sigma_z_m
    visible = np.isfinite(sigma)
    levels = _levels(sigma[visible], required_m)
    if visible.any():
        colour = viridis_rgb((sigma[visible] - levels[0]) / (levels[1] - levels[0]))
        rgb[visible] = 0.35 * rgb[visible] + 0.65 * colour
    for code, colour in MASK_COLORS.items():
        where = result.mask == code
        rgb[where] = 0.4 * rgb[where] + 0.6 * np.array(colour, dtype=float)
    outside = result.mask == OUTSIDE
    rgb[outside] *= 0.75
    rgba = np.empty((rows, cols, 4), dtype=np.uint8)
    rgba[:, :, :3] = np.clip(rgb, 0, 255).astype(np.uint8)
    rgba[:, :, 3] = 255
    # The contour: rows south to north (increasing y), between visible cells only.
    field = np.where(visible, sigma, np.inf)[::-1]
    contour = contour_segments(field, required_m, xs, ys[::-1], where=visible[::-1])  # not round the masks
    lines = []
    for line in result.lines:
        (x0, y0), (x1, y1) = line.endpoints_xy()
        e, n = block_frame.to_en(np.array([x0, x1]), np.array([y0, y1]))
        lx, ly = dem.from_crs(block_frame.crs, e, n)
        lines.append((line.number, np.asarray(lx, dtype=float), np.asarray(ly, dtype=float)))
    rect = (dem.x0, dem.y0 - rows * dem.dy, cols * dem.dx, rows * dem.dy)
    aspect = (dy_m / dem.dy) / (dx_m / dem.dx)  # metres per y unit over metres per x unit: 1/cos(lat) in degrees
    return TerrainViewData(rgba, rect, aspect, levels, contour, tuple(lines), result, required_m, geographic)


def hillshade(heights_m: np.ndarray, dx_m: float, dy_m: float, azimuth_deg: float = 315.0,
              altitude_deg: float = 45.0) -> np.ndarray:
    """Hillshade (0–1) of a north-up grid, lit from ``azimuth_deg`` (clockwise from north) at ``altitude_deg``.

    NODATA cells (NaN) are drawn mid-grey.
    """
    z = np.nan_to_num(np.asarray(heights_m, dtype=np.float64), nan=float(np.nanmean(heights_m))
                      if np.isfinite(heights_m).any() else 0.0)
    if z.shape[0] < 2 or z.shape[1] < 2:
        return np.full(z.shape, 0.5, dtype=np.float32)
    # Rows run south: ∂z/∂north = −∂z/∂row.
    dz_drow, dz_dcol = np.gradient(z, dy_m, dx_m)
    dz_dx, dz_dy = dz_dcol, -dz_drow
    azimuth, altitude = math.radians(azimuth_deg), math.radians(altitude_deg)
    light = np.array([math.sin(azimuth) * math.cos(altitude), math.cos(azimuth) * math.cos(altitude),
                      math.sin(altitude)])
    norm = np.sqrt(dz_dx**2 + dz_dy**2 + 1.0)
    shade = (-dz_dx * light[0] - dz_dy * light[1] + light[2]) / norm
    shade = np.clip(shade, 0.0, 1.0)
    shade[~np.isfinite(heights_m)] = 0.5
    return shade.astype(np.float32)


def _levels(sigma: np.ndarray, required_m: float) -> tuple[float, float]:
    if sigma.size == 0:
        return (0.0, max(required_m, 1.0))
    low, high = float(np.percentile(sigma, 1)), float(np.percentile(sigma, 99))
    high = max(high, required_m * 1.05, low + 1e-6)
    return (min(low, required_m * 0.5), high)


def viridis_rgb(t: np.ndarray) -> np.ndarray:
    """RGB (float, 0–255) of the map's σz colours at ``t`` in [0, 1] (clipped): viridis at five stops."""
    t = np.clip(t, 0.0, 1.0) * (len(_VIRIDIS) - 1)
    stops = np.arange(len(_VIRIDIS))
    return np.stack([np.interp(t, stops, _VIRIDIS[:, c]) for c in range(3)], axis=-1)
