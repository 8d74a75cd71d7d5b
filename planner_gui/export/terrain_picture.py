"""The terrain map of the workbook and the proposal: σz over a hillshade of the DEM, the masks, the requirement
contour and the lines, drawn with numpy and Pillow (no Qt) from the terrain map's own picture
(`terrain_view_data`)."""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw

from ..terrain.evaluate import MASK_WORDS, TerrainResult
from ..terrain.view import MASK_COLORS, terrain_view_data, viridis_rgb

LINE_RGB = (20, 20, 20)
CONTOUR_RGB = (214, 39, 40)
MAX_SIDE_PX = 560


@dataclass(frozen=True)
class TerrainPicture:
    """A rendered terrain map and the σz its colour scale spans."""

    png: bytes
    levels: tuple[float, float]
    """σz (m) at the dark and at the light end of the colours (`sigma_legend`)."""


def render_terrain_png(result: TerrainResult, required_m: float, block_frame, size_px: int = MAX_SIDE_PX) -> bytes:
    """PNG of one scenario's terrain map (`terrain_picture`)."""
    return terrain_picture(result, required_m, block_frame, size_px).png


def terrain_picture(result: TerrainResult, required_m: float, block_frame,
                    size_px: int = MAX_SIDE_PX) -> TerrainPicture:
    """One scenario's terrain map as a PNG, its longer side ``size_px`` pixels, north up, with its σz levels.

    Parameters
    ----------
    result : TerrainResult
        σz and the masks over the DEM (`evaluate_terrain`).
    required_m : float
        The requirement (m, 1σ): its contour is drawn in red.
    block_frame
        The located block's `BlockFrame` (the lines are drawn in the DEM's CRS through it).
    size_px : int
        Length of the picture's longer side, pixels.
    """
    data = terrain_view_data(result, required_m, block_frame)
    rows, cols = data.rgba.shape[:2]
    x0, y0, width, height = data.rect
    shown_height = height * data.aspect  # on screen: a degree of latitude is longer than one of longitude
    scale = size_px / max(width, shown_height)
    size = (max(1, round(width * scale)), max(1, round(shown_height * scale)))
    image = Image.fromarray(np.ascontiguousarray(data.rgba[:, :, :3]), "RGB").resize(size, Image.Resampling.NEAREST)
    draw = ImageDraw.Draw(image)

    def pixels(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.column_stack(((x - x0) / width * size[0], (1.0 - (y - y0) / height) * size[1]))

    cx, cy = data.contour
    points = pixels(np.asarray(cx, dtype=float), np.asarray(cy, dtype=float))
    # NaN separates the contour's pieces.
    piece: list[tuple[float, float]] = []
    for px, py in list(points) + [(np.nan, np.nan)]:
        if np.isfinite(px) and np.isfinite(py):
            piece.append((float(px), float(py)))
            continue
        if len(piece) > 1:
            draw.line(piece, fill=CONTOUR_RGB, width=2)
        piece = []
    for _number, lx, ly in data.lines:
        ends = pixels(lx, ly)
        draw.line([tuple(map(float, p)) for p in ends], fill=LINE_RGB, width=1)
    buffer = io.BytesIO()
    image.save(buffer, "PNG", optimize=True)
    return TerrainPicture(buffer.getvalue(), data.levels)


def mask_legend() -> tuple[tuple[str, str], ...]:
    """(hex colour, words) of each mask code the picture shows, for the sheet's legend."""
    return tuple(("{:02X}{:02X}{:02X}".format(*colour), MASK_WORDS[code]) for code, colour in MASK_COLORS.items())


def sigma_legend(steps: int) -> tuple[str, ...]:
    """Hex colours of σz from the low to the high end of the picture's levels, at ``steps`` even steps
    (unblended: on the map they lie over the hillshade)."""
    return tuple("{:02X}{:02X}{:02X}".format(*(round(v) for v in rgb)) for rgb in viridis_rgb(np.linspace(0, 1, steps)))
