"""A picture of the flow: particle panels drawn by a renderer, then labels and a colour bar drawn with Pillow.

Layout (one panel for a run's frame, two or more side by side for a comparison):

    +--------------------------------------------------+---------+
    | title (scene name)                   t = 4.00 s   |  label  |
    | subtitle (scene description)       dp = 0.008 m   |  unit   |
    | +----------------------------------------------+  |  +--+   |
    | |  particles: fluid coloured, walls dark grey, |  |  |  | hi|
    | |  baffle light grey, on a pale background     |  |  |  |   |
    | +----------------------------------------------+  |  +--+ lo|
    +--------------------------------------------------+---------+

Both renderers (GGUI and the ti.GUI fallback) only draw the particle panels, so the
layout is the same whichever draws them.  The picture's sides are padded to
multiples of 16 px, which video encoders need.
"""
from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .. import scene
from . import colormaps
from .quantities import QUANTITIES, fluid_values
from .state import FlowState

PAGE = (255, 255, 255)
BACKGROUND = (0.88, 0.89, 0.91)  # inside the panel: pale grey, so white (zero vorticity) fluid still shows
WALL = (0.25, 0.25, 0.27)
BAFFLE = (0.58, 0.58, 0.60)
PAD = 16
GAP = 32  # between panels
HEADER = 60
BAR_COLUMN = 130
BAR_WIDTH = 24
BLOCK = 16  # picture sides are multiples of this


@functools.lru_cache(maxsize=None)
def font(size: int):
    """DejaVu Sans where installed, else Pillow's built-in scalable font."""
    for path in ("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "DejaVuSans.ttf"):
        try:
            return ImageFont.truetype(path, size)
        except OSError:
            pass
    return ImageFont.load_default(size=size)


@dataclass
class Panel:
    """One drawn particle panel and its header."""
    image: np.ndarray  # (height, width, 3) uint8
    title: str
    subtitle: str
    t: float
    dp: float


def particle_colours(state: FlowState, quantity: str, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """(points in [0, 1]^2, RGB) in drawing order: walls and baffle first, then the fluid."""
    q = QUANTITIES[quantity]
    wall, baffle, fluid = state.kind == scene.WALL, state.kind == scene.BAFFLE, state.fluid
    rgb = np.concatenate([np.tile(WALL, (int(wall.sum()), 1)), np.tile(BAFFLE, (int(baffle.sum()), 1)),
                          colormaps.colours(q.table, fluid_values(quantity, state), lo, hi)])
    x = np.concatenate([state.x[wall], state.x[baffle], state.x[fluid]])
    return state.view.unit(x), rgb


def draw_panel(renderer, state: FlowState, quantity: str, lo: float, hi: float) -> Panel:
    points, rgb = particle_colours(state, quantity, lo, hi)
    image = renderer.draw(state.view.size, points, rgb, state.view.radius_px(state.dp), BACKGROUND)
    return Panel(image, state.title, state.subtitle, state.t, state.dp)


def _round_up(n: int) -> int:
    return -(-n // BLOCK) * BLOCK


def panel_origin(index: int, panel_width: int) -> tuple[int, int]:
    """Top-left pixel of panel `index` in the composed picture."""
    return PAD + index * (panel_width + GAP), PAD + HEADER


def compose(panels: list[Panel], quantity: str, lo: float, hi: float) -> Image.Image:
    """Panels side by side under their headers, one colour bar for all of them."""
    pw = max(p.image.shape[1] for p in panels)
    ph = max(p.image.shape[0] for p in panels)
    width = _round_up(PAD + len(panels) * pw + (len(panels) - 1) * GAP + PAD + BAR_COLUMN)
    height = _round_up(PAD + HEADER + ph + PAD)
    page = Image.new("RGB", (width, height), PAGE)
    draw = ImageDraw.Draw(page)
    big, small = font(22), font(15)
    for i, p in enumerate(panels):
        x0, y0 = panel_origin(i, pw)
        page.paste(Image.fromarray(p.image), (x0, y0))
        draw.text((x0, PAD), p.title, fill=(0, 0, 0), font=big)
        draw.text((x0, PAD + 30), p.subtitle, fill=(70, 70, 70), font=small)
        draw.text((x0 + p.image.shape[1], PAD), f"t = {p.t:.2f} s", fill=(0, 0, 0), font=big, anchor="ra")
        draw.text((x0 + p.image.shape[1], PAD + 30), f"dp = {p.dp:g} m", fill=(70, 70, 70), font=small, anchor="ra")
    _colour_bar(draw, page, QUANTITIES[quantity], lo, hi, panel_origin(len(panels) - 1, pw)[0] + pw + PAD,
                PAD + HEADER, ph)
    return page


def _colour_bar(draw, page, q, lo, hi, x0, y0, panel_height):
    label, small = font(17), font(15)
    draw.text((x0 + 4, y0 - 44), q.label, fill=(0, 0, 0), font=label)
    draw.text((x0 + 4, y0 - 22), f"({q.unit})", fill=(70, 70, 70), font=small)
    bar_h = max(40, int(panel_height * 0.85))
    top = y0 + (panel_height - bar_h) // 2
    s = np.linspace(1.0, 0.0, bar_h)  # top row is hi
    column = colormaps.to_uint8(colormaps.colours(q.table, lo + s * (hi - lo), lo, hi))
    page.paste(Image.fromarray(np.repeat(column[:, None, :], BAR_WIDTH, axis=1)), (x0 + 4, top))
    draw.rectangle([x0 + 4, top, x0 + 4 + BAR_WIDTH - 1, top + bar_h - 1], outline=(0, 0, 0))
    if q.signed:  # which way positive turns (z out of the picture)
        tiny = font(13)
        draw.text((x0 + 4, top - 4), "counter-clockwise", fill=(70, 70, 70), font=tiny, anchor="ld")
        draw.text((x0 + 4, top + bar_h + 4), "clockwise", fill=(70, 70, 70), font=tiny, anchor="la")
    for value in ticks(lo, hi):
        y = top + int(round((hi - value) / (hi - lo) * (bar_h - 1)))
        draw.line([x0 + 4 + BAR_WIDTH, y, x0 + 4 + BAR_WIDTH + 5, y], fill=(0, 0, 0))
        draw.text((x0 + 4 + BAR_WIDTH + 9, y), _tick(value), fill=(0, 0, 0), font=small, anchor="lm")


def ticks(lo: float, hi: float) -> list[float]:
    """Round tick values on [lo, hi], both ends included: the first step of 5, 2.5, 2 or 1 (then
    4, 3 or 1.5) times a power of ten that divides the range into 4 to 8 intervals."""
    span = hi - lo
    top = 10.0 ** math.floor(math.log10(span))
    steps = [m * p for group in ((5.0, 2.5, 2.0, 1.0), (4.0, 3.0, 1.5)) for p in (top, top / 10, top / 100)
             for m in group]

    def whole(x: float) -> bool:
        return abs(x - round(x)) < 1e-6

    step = next((st for st in steps if 4 - 1e-9 <= span / st <= 8 + 1e-9 and whole(lo / st) and whole(hi / st)),
                span / 4)
    first = math.ceil(lo / step - 1e-6)
    return [k * step for k in range(first, math.floor(hi / step + 1e-6) + 1)]


def _tick(value: float) -> str:
    if abs(value) < 1e-12:
        return "0"
    return f"{value:.4g}"


def render(renderer, states: list[FlowState], quantity: str, lo: float, hi: float) -> Image.Image:
    """The picture of one or more states on the colour range [lo, hi]."""
    return compose([draw_panel(renderer, s, quantity, lo, hi) for s in states], quantity, lo, hi)


def save_png(image: Image.Image, path: Path, compress_level: int = 6) -> Path:
    """Write `path` whole or not at all (a temporary name, then renamed); level 1 is fast, 9 small."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    image.save(tmp, format="PNG", compress_level=compress_level)
    os.replace(tmp, path)
    return path
