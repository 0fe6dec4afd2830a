# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""Contact sheets (labelled grids of tiles) and animated GIFs, written atomically as PNG/GIF."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .atomic import atomic_output


def to_display(data: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """(H, W, C) data -> (H, W, 3) uint8: scaled, clamped to [0, 1], sRGB-encoded (data, not colour managed)."""
    rgb = data if data.shape[2] >= 3 else np.repeat(data[..., :1], 3, axis=2)
    x = np.clip(np.nan_to_num(rgb[..., :3] * scale), 0.0, 1.0)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return (srgb * 255 + 0.5).astype(np.uint8)


def display_data(tiles: Sequence[np.ndarray], scale: float | None = None) -> tuple[list[np.ndarray], str]:
    """Data tiles -> uint8 tiles on one common scale: 1/max|value| (signed data: 0.5/max|value| centred on
    grey) unless `scale` is given; also returns the note for a title ("x<scale>[ +0.5]")."""
    signed = any(float(np.nanmin(t)) < 0 for t in tiles)
    if scale is None:
        peak = max(float(np.nanmax(np.abs(t))) for t in tiles) or 1.0
        scale = (0.5 if signed else 1.0) / peak
    shown = [to_display(t * scale + (0.5 if signed else 0.0), 1.0) for t in tiles]
    return shown, f"x{scale:.3g}" + (" +0.5" if signed else "")


def contact_sheet(tiles: Sequence[np.ndarray], labels: Sequence[str], cols: int | None = None,
                  title: str | None = None, pad: int = 6, font_size: int = 14):
    """Grid of uint8 (H, W, 3) tiles with a label (may hold newlines) under each; returns a PIL image."""
    from PIL import Image, ImageDraw, ImageFont  # Pillow: only where an image is written

    n = len(tiles)
    cols = cols or int(math.ceil(math.sqrt(n)))
    rows = int(math.ceil(n / cols))
    th = max(t.shape[0] for t in tiles)
    tw = max(t.shape[1] for t in tiles)
    font = ImageFont.load_default(size=font_size)
    lines = max(1, max((lab.count("\n") + 1 for lab in labels), default=1))
    label_h = lines * (font_size + 3) + 4
    title_h = font_size + 12 if title else 0
    sheet = Image.new("RGB", (cols * (tw + pad) + pad, title_h + rows * (th + label_h + pad) + pad), (24, 24, 24))
    draw = ImageDraw.Draw(sheet)
    if title:
        draw.text((pad, pad), title, font=font, fill=(235, 235, 235))
    for i, (tile, label) in enumerate(zip(tiles, labels)):
        r, c = divmod(i, cols)
        x = pad + c * (tw + pad)
        y = title_h + pad + r * (th + label_h + pad)
        sheet.paste(Image.fromarray(tile), (x, y))
        draw.multiline_text((x + 2, y + th + 2), label, font=font, fill=(220, 220, 220), spacing=3)
    return sheet


def save_image(img, path: str) -> None:
    """Save a PIL image (format from the extension) via temp file + rename."""
    with atomic_output(path) as tmp:
        img.save(tmp, format=path.rsplit(".", 1)[-1].upper().replace("JPG", "JPEG"))


def save_gif(frames: Sequence[np.ndarray], path: str, fps: float = 12.0) -> None:
    """Animated GIF of uint8 (H, W, 3) frames, looping."""
    from PIL import Image  # Pillow: only where an image is written

    images = [Image.fromarray(f) for f in frames]
    with atomic_output(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(round(1000 / fps)), loop=0, optimize=False)
