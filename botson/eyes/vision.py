"""What a vision model gets: the frame as a small JPEG in an OpenAI-compatible image content part."""

from __future__ import annotations

import base64
from typing import Any

import numpy as np

JPEG_QUALITY = 80


def jpeg_of(rgb: np.ndarray, max_side_px: int = 512) -> bytes:
    """The frame downscaled so its longer side is at most max_side_px, as JPEG bytes (never written to disk)."""
    import cv2

    height, width = rgb.shape[:2]
    scale = min(1.0, max_side_px / max(height, width))
    if scale < 1.0:
        rgb = cv2.resize(rgb, (round(width * scale), round(height * scale)), interpolation=cv2.INTER_AREA)
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:
        raise ValueError("cannot encode the frame as JPEG")
    return data.tobytes()


def image_part(jpeg: bytes) -> dict[str, Any]:
    """An OpenAI chat content part carrying the JPEG as a data URL."""
    url = "data:image/jpeg;base64," + base64.b64encode(jpeg).decode("ascii")
    return {"type": "image_url", "image_url": {"url": url, "detail": "low"}}


def user_content(text: str, jpeg: bytes | None) -> str | list[dict[str, Any]]:
    """The user's message content: plain text, or text and the image when there is a frame."""
    if jpeg is None:
        return text
    return [{"type": "text", "text": text}, image_part(jpeg)]


def with_sight(messages: list[Any], jpeg: bytes | None, line: str, images: bool) -> list[Any]:
    """The request's messages with what the camera saw added to the last user message.

    images: the model sees (brain.vision): the frame goes as an image content part.
    Otherwise one short line from the detector is put before the person's words.
    The history keeps the words only: no frame is ever stored.
    """
    if not messages or messages[-1].get("role") != "user":
        return messages
    last = dict(messages[-1])
    text = str(last.get("content", ""))
    if images and jpeg is not None:
        last["content"] = user_content(text, jpeg)
    elif line:
        last["content"] = f"(You see: {line}.) {text}"
    else:
        return messages
    return [*messages[:-1], last]
