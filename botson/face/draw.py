"""Draw a FaceState as an image: two eyes and a mouth, shaped by the expression (Pillow).

The same drawing serves the OLED (128x64, one bit) and a full screen (any size).
"""

from __future__ import annotations

from PIL import Image, ImageDraw

from botson.face.state import FaceState

Ink = float | tuple[int, ...]
"""A Pillow fill: 255 in one-bit and grey images, (r, g, b) in colour ones."""

MOUTH_CURVE = {"happy": 1.0, "greeting": 0.7, "dance": 1.0, "sad": -0.8, "serious": 0.0, "neutral": 0.2}
"""How much the mouth smiles (1) or frowns (-1) per expression."""
GAZE_SHIFT = 0.08
"""How far the eyes move when looking fully to one side, fraction of the width."""
LID_SLANT = ("sad", "serious")
"""Expressions with a slanted eyelid (sad droops outwards, serious frowns inwards)."""


def draw_face(state: FaceState, size: tuple[int, int] = (128, 64), mode: str = "1") -> Image.Image:
    """The face as a new image of `size` ('1' for an OLED, 'RGB' for a screen)."""
    width, height = size
    image = Image.new(mode, size, 0)
    pen = ImageDraw.Draw(image)
    ink: Ink = 255 if mode in ("1", "L") else (255, 255, 255)
    _eyes(pen, state, width, height, ink)
    _mouth(pen, state, width, height, ink)
    return image


def _eyes(pen: ImageDraw.ImageDraw, state: FaceState, width: int, height: int, ink: Ink) -> None:
    """Two eyes; shut is a line; happy eyes are arcs; sad and serious have slanted lids."""
    radius = max(int(height * 0.16), 2)
    shift = -int(state.gaze_x * width * GAZE_SHIFT)  # the robot's right is the left of the picture facing out
    for side in (-1, 1):
        cx, cy = width // 2 + side * int(width * 0.2) + shift, int(height * 0.35)
        if state.eyes_open < 0.5:
            pen.line((cx - radius, cy, cx + radius, cy), fill=ink, width=2)
        elif state.expression in ("happy", "dance"):
            pen.arc((cx - radius, cy - radius, cx + radius, cy + radius), 180, 360, fill=ink, width=3)
        else:
            pen.ellipse((cx - radius, cy - radius, cx + radius, cy + radius), fill=ink)
            _lid(pen, state.expression, side, cx, cy, radius)


def _lid(pen: ImageDraw.ImageDraw, expression: str, side: int, cx: int, cy: int, radius: int) -> None:
    """A slanted eyelid cut out of the eye: sad droops at the outer corner, serious at the inner one."""
    if expression not in LID_SLANT:
        return
    depth = int(radius * 1.1)
    outer_low = (expression == "sad") == (side == -1)
    left_drop, right_drop = (depth, 0) if outer_low else (0, depth)
    top = cy - radius - 2
    pen.polygon([(cx - radius - 1, top), (cx + radius + 1, top), (cx + radius + 1, top + right_drop),
                 (cx - radius - 1, top + left_drop)], fill=0)


def _mouth(pen: ImageDraw.ImageDraw, state: FaceState, width: int, height: int, ink: Ink) -> None:
    """A curve that smiles or frowns, opening into an ellipse as the mouth opens."""
    half = int(width * 0.14)
    cx, cy = width // 2, int(height * 0.75)
    open_px = int(state.mouth_open * height * 0.18)
    if open_px >= 2:
        pen.ellipse((cx - half // 2, cy - open_px // 2, cx + half // 2, cy + open_px // 2), fill=ink)
        return
    bend = int(MOUTH_CURVE.get(state.expression, 0.0) * height * 0.08)
    if bend == 0:
        pen.line((cx - half, cy, cx + half, cy), fill=ink, width=2)
    elif bend > 0:
        pen.arc((cx - half, cy - bend, cx + half, cy + bend), 0, 180, fill=ink, width=2)
    else:
        pen.arc((cx - half, cy + bend, cx + half, cy - bend), 180, 360, fill=ink, width=2)
