"""Test pictures made from scikit-image's bundled photos: faces with known boxes, scenes with none.

The astronaut photo's face (its box measured once, below) is pasted into other
photos at known places and sizes: one person near, far, off-centre, two people.
Photos without people (coffee, rocket, a cat, bricks...) are the no-face set.
A synthetic video moves the same face across the frame, stops, and moves back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from botson.eyes.faces import Face

ASTRONAUT_FACE_PX = (172, 64, 110, 114)
"""Left, top, width, height of the face in skimage.data.astronaut() (512×512), by eye and mediapipe."""

FRAME_SIZE = (320, 240)
"""Width, height of every test picture, as the eyes see it."""


@dataclass(frozen=True)
class Scene:
    """A test picture and the faces that are truly in it."""

    name: str
    rgb: np.ndarray
    faces: list[Face]


def _resized(rgb: np.ndarray, width: int, height: int) -> np.ndarray:
    """An RGB image resized (OpenCV, area interpolation)."""
    import cv2

    return cv2.resize(rgb, (width, height), interpolation=cv2.INTER_AREA)


def _rgb(image: np.ndarray) -> np.ndarray:
    """Grey or RGBA as RGB uint8."""
    if image.ndim == 2:
        image = np.stack([image] * 3, axis=-1)
    return np.ascontiguousarray(image[:, :, :3].astype(np.uint8))


def background(name: str) -> np.ndarray:
    """A scikit-image photo without people, as a 320×240 frame."""
    from skimage import data

    return _resized(_rgb(getattr(data, name)()), *FRAME_SIZE)


def head_patch(face_px: int) -> tuple[np.ndarray, tuple[int, int, int, int]]:
    """The astronaut's head and shoulders scaled so the face is face_px wide; and the face's box in the patch."""
    from skimage import data

    left, top, width, height = ASTRONAUT_FACE_PX
    margin = width  # a head needs context (hair, shoulders) to look like one
    x0, y0 = max(0, left - margin), max(0, top - margin // 2)
    x1, y1 = min(512, left + width + margin), min(512, top + height + margin)
    crop = data.astronaut()[y0:y1, x0:x1]
    scale = face_px / width
    patch = _resized(crop, max(1, round(crop.shape[1] * scale)), max(1, round(crop.shape[0] * scale)))
    box = (round((left - x0) * scale), round((top - y0) * scale), face_px, round(height * scale))
    return patch, box


def paste(frame: np.ndarray, face_px: int, centre_x: float, centre_y: float) -> Face:
    """Paste a head with its face centred at (centre_x, centre_y) (fractions); returns the true face box."""
    patch, (bx, by, bw, bh) = head_patch(face_px)
    height, width = frame.shape[:2]
    ox = round(centre_x * width - bx - bw / 2)
    oy = round(centre_y * height - by - bh / 2)
    px0, py0 = max(0, -ox), max(0, -oy)
    fx0, fy0 = max(0, ox), max(0, oy)
    fx1, fy1 = min(width, ox + patch.shape[1]), min(height, oy + patch.shape[0])
    frame[fy0:fy1, fx0:fx1] = patch[py0:py0 + fy1 - fy0, px0:px0 + fx1 - fx0]
    return Face(x=centre_x, y=centre_y, w=bw / width, h=bh / height, score=1.0)


NO_FACE_PHOTOS = ("coffee", "rocket", "chelsea", "brick", "coins", "hubble_deep_field", "immunohistochemistry",
                  "horse", "grass", "gravel", "retina", "moon")
"""scikit-image photos without a human face."""

FACE_SCENES = (
    ("near, centred", "coffee", [(90, 0.5, 0.5)]),
    ("middle, left", "rocket", [(60, 0.25, 0.45)]),
    ("middle, right", "brick", [(60, 0.78, 0.5)]),
    ("far away", "coffee", [(28, 0.6, 0.4)]),
    ("far, corner", "grass", [(30, 0.15, 0.25)]),
    ("two people", "rocket", [(55, 0.28, 0.5), (45, 0.74, 0.45)]),
    ("near, top edge", "gravel", [(80, 0.45, 0.3)]),
    ("on a photo of people", "chelsea", [(50, 0.5, 0.55)]),
)
"""(name, background, [(face width px, centre x, centre y), ...])."""


def face_scenes() -> list[Scene]:
    """Pictures with faces at known places."""
    scenes = []
    for name, photo, heads in FACE_SCENES:
        frame = background(photo)
        faces = [paste(frame, size, x, y) for size, x, y in heads]
        scenes.append(Scene(name, frame, faces))
    scenes.append(Scene("the astronaut photo", _resized(_camera_astronaut(), *FRAME_SIZE), [_astronaut_face()]))
    return scenes


def _camera_astronaut() -> np.ndarray:
    """The astronaut photo cut to 4:3."""
    from skimage import data

    return data.astronaut()[64:448]


def _astronaut_face() -> Face:
    """Where the face is in _camera_astronaut(), as fractions."""
    left, top, width, height = ASTRONAUT_FACE_PX
    return Face(x=(left + width / 2) / 512, y=(top - 64 + height / 2) / 384, w=width / 512, h=height / 384, score=1.0)


def no_face_scenes() -> list[Scene]:
    """Pictures with nobody in them."""
    return [Scene(name, background(name), []) for name in NO_FACE_PHOTOS]


def hit(found: Face, truth: Face) -> bool:
    """A detection counts when its centre falls inside the true face box."""
    return abs(found.x - truth.x) <= truth.w / 2 and abs(found.y - truth.y) <= truth.h / 2
