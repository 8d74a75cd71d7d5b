"""σz pictures for the workbook: a perceptual colour map and PNG rendering (numpy + Pillow only)."""

from __future__ import annotations

import io
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

# viridis (van der Walt & Smith, matplotlib's default) at 11 evenly spaced points; interpolated
# linearly in between, which stays within a few units of the full 256-entry table.
VIRIDIS_ANCHORS: tuple[str, ...] = (
    "440154", "482576", "414487", "35608D", "2A788E", "21908C",
    "22A884", "43BF71", "7AD151", "BBDF27", "FDE725",
)
NO_GEOMETRY_RGB = (200, 200, 200)
BACKGROUND_RGB = (255, 255, 255)
TEXT_RGB = (30, 30, 30)


def _anchor_table() -> np.ndarray:
    return np.array([[int(h[i:i + 2], 16) for i in (0, 2, 4)] for h in VIRIDIS_ANCHORS], dtype=float)


def viridis(fraction: np.ndarray) -> np.ndarray:
    """RGB of the viridis colour map at ``fraction`` in [0, 1] (clipped).

    Parameters
    ----------
    fraction : array, any shape
        Position on the colour map; NaN gives `NO_GEOMETRY_RGB`.

    Returns
    -------
    ndarray of uint8, shape ``fraction.shape + (3,)``
    """
    fraction = np.asarray(fraction, dtype=float)
    table = _anchor_table()
    positions = np.linspace(0.0, 1.0, len(table))
    clipped = np.clip(np.nan_to_num(fraction, nan=0.0), 0.0, 1.0)
    rgb = np.stack([np.interp(clipped, positions, table[:, c]) for c in range(3)], axis=-1)
    rgb[np.isnan(fraction)] = NO_GEOMETRY_RGB
    return np.round(rgb).astype(np.uint8)


def color_scale_hex(tint: float = 0.45) -> tuple[str, str, str]:
    """Start, middle and end colours of viridis for a 3-colour spreadsheet colour scale.

    Blended with white by ``tint`` so that black numbers stay readable on the
    dark end; the order of lightness (and so the reading) is kept.
    """
    table = _anchor_table()
    picks = table[[0, len(table) // 2, len(table) - 1]]
    blended = np.round(picks + (255.0 - picks) * tint).astype(int)
    return tuple("".join(f"{v:02X}" for v in rgb) for rgb in blended)  # type: ignore[return-value]


# Fonts with σ and arrows, found by Pillow in the usual system folders (Linux, Windows, macOS).
UNICODE_FONTS = ("DejaVuSans.ttf", "LiberationSans-Regular.ttf", "arial.ttf", "Arial.ttf",
                 "Arial Unicode.ttf", "segoeui.ttf")


@dataclass(frozen=True)
class _Labels:
    font: ImageFont.ImageFont | ImageFont.FreeTypeFont
    small: ImageFont.ImageFont | ImageFont.FreeTypeFont
    title: str
    x_axis_1d: str
    x_axis_2d: str
    y_axis: str


@lru_cache(maxsize=1)
def _labels() -> _Labels:
    """Unicode labels in a system font that has σ; plain ASCII in Pillow's own font otherwise."""
    for name in UNICODE_FONTS:
        try:
            font, small = ImageFont.truetype(name, 13), ImageFont.truetype(name, 11)
        except OSError:
            continue
        return _Labels(font, small, "σz (m, 1σ) over the region", "x (km) across track from line 1",
                       "x (km) →", "y (km) ↓")
    try:
        font, small = ImageFont.load_default(size=13), ImageFont.load_default(size=11)
    except (OSError, ValueError, ImportError):  # Pillow built without FreeType: the bitmap font
        font = small = ImageFont.load_default()
    return _Labels(font, small, "sigma z (m, 1 sigma) over the region", "x (km) across track from line 1",
                   "x (km)", "y (km)")


def _levels(sigma_z_m: np.ndarray) -> tuple[float, float]:
    finite = sigma_z_m[np.isfinite(sigma_z_m)]
    if finite.size == 0:
        return 0.0, 1.0
    low, high = float(finite.min()), float(finite.max())
    return (low, high) if high > low else (low, low + 1.0)


def _label(value: float) -> str:
    return f"{value:,.0f}" if abs(value) >= 100 else f"{value:.1f}"


def render_sigma_png(
    sigma_z_m: np.ndarray,
    x_km: tuple[float, float],
    y_km: tuple[float, float] | None = None,
    size_px: int = 320,
    levels: tuple[float, float] | None = None,
    required_m: float | None = None,
) -> bytes:
    """A PNG of σz with a colour bar and axis extents.

    Parameters
    ----------
    sigma_z_m : ndarray, shape (N,) or (N, N)
        σz in metres; 2-D rows follow y (drawn top to bottom, as the grid sheet
        lists them) and columns x.  NaN (no stereo geometry) is drawn grey.
    x_km, y_km : (start, stop)
        Extent of the region along x (and y for 2-D), kilometres.
    size_px : int
        Width of the plot area in pixels.
    levels : (low, high), optional
        σz (m) at the two ends of the colour map (one scale for many pictures);
        by default the picture's own least and greatest σz.
    required_m : float, optional
        The requirement, marked on the colour bar.

    Returns
    -------
    bytes
        The PNG file.
    """
    sigma = np.asarray(sigma_z_m, dtype=float)
    low, high = levels if levels is not None and levels[1] > levels[0] else _levels(sigma)
    has_no_geometry = bool(np.isnan(sigma).any())
    # More samples than pixels add nothing to the picture: keep about two per pixel.
    stride = max(1, sigma.shape[-1] // (2 * size_px))
    sigma = sigma[::stride, ::stride] if sigma.ndim == 2 else sigma[::stride]
    labels = _labels()
    font, small = labels.font, labels.small
    rgb = viridis((sigma - low) / (high - low))
    plot_h = size_px if sigma.ndim == 2 else max(24, size_px // 8)
    plot = Image.fromarray(rgb if sigma.ndim == 2 else rgb[None, :, :], "RGB")
    plot = plot.resize((size_px, plot_h), Image.Resampling.NEAREST)

    margin_l, margin_t, bar_w, gap = 56, 26, 16, 14
    label_w = 64
    width = margin_l + size_px + gap + bar_w + label_w
    height = margin_t + max(plot_h, 120 if sigma.ndim == 1 else 0) + 46
    image = Image.new("RGB", (width, height), BACKGROUND_RGB)
    image.paste(plot, (margin_l, margin_t))
    draw = ImageDraw.Draw(image)
    draw.text((margin_l, 4), labels.title, fill=TEXT_RGB, font=font)

    bottom = margin_t + plot_h
    draw.text((margin_l, bottom + 4), _label(x_km[0]), fill=TEXT_RGB, font=small)
    right_label = _label(x_km[1])
    draw.text((margin_l + size_px - draw.textlength(right_label, font=small), bottom + 4),
              right_label, fill=TEXT_RGB, font=small)
    axis_title = labels.x_axis_1d if y_km is None else labels.x_axis_2d
    draw.text((margin_l + size_px / 2 - draw.textlength(axis_title, font=small) / 2, bottom + 20),
              axis_title, fill=TEXT_RGB, font=small)
    if y_km is not None:
        draw.text((4, margin_t), _label(y_km[0]), fill=TEXT_RGB, font=small)
        draw.text((4, bottom - 14), _label(y_km[1]), fill=TEXT_RGB, font=small)
        draw.text((4, margin_t + plot_h / 2 - 7), labels.y_axis, fill=TEXT_RGB, font=small)

    bar_h = max(plot_h, 120)
    bar_x = margin_l + size_px + gap
    ramp = viridis(np.linspace(1.0, 0.0, bar_h))[:, None, :].repeat(bar_w, axis=1)
    image.paste(Image.fromarray(np.ascontiguousarray(ramp), "RGB"), (bar_x, margin_t))
    draw.text((bar_x + bar_w + 4, margin_t - 2), _label(high), fill=TEXT_RGB, font=small)
    draw.text((bar_x + bar_w + 4, margin_t + bar_h - 12), _label(low), fill=TEXT_RGB, font=small)
    if required_m is not None and low <= required_m <= high:
        mark_y = margin_t + (high - required_m) / (high - low) * (bar_h - 1)
        draw.line((bar_x - 4, mark_y, bar_x + bar_w + 2, mark_y), fill=(200, 0, 0), width=2)
        draw.text((bar_x + bar_w + 4, mark_y - 7), f"req. {_label(required_m)}", fill=(200, 0, 0), font=small)
    if has_no_geometry:
        draw.rectangle((margin_l, bottom + 36, margin_l + 10, bottom + 44), fill=NO_GEOMETRY_RGB)
        draw.text((margin_l + 14, bottom + 32), "no stereo geometry", fill=TEXT_RGB, font=small)

    buffer = io.BytesIO()
    image.save(buffer, format="PNG", compress_level=1)
    return buffer.getvalue()


def image_size(png: bytes) -> tuple[int, int]:
    """(width, height) in pixels of a PNG."""
    with Image.open(io.BytesIO(png)) as image:
        return image.size

