"""The reply's Gesture field, for profiles that let the model choose or compose the gesture.

`gesture_schema(profile)` is the JSON-schema property the reply adds between
Sentiment and Response (nothing for the paper's profiles), and
`read_gesture(raw)` takes the field's value out of a reply as soon as it is
complete, while the reply still streams: a library name as it is, composed
keyframes as JSON text (checked by botson.body.check before anything moves).
"""

from __future__ import annotations

import json
import re
from typing import Any

from botson.body.base import JOINTS
from botson.profile import Profile

MAX_SCHEMA_FRAMES = 5
"""Keyframes the compose schema lets a model write (the check allows more from files)."""
TOKENS_PER_FRAME = 30
"""Room in the reply for one composed keyframe, tokens (the 7 joints' names and numbers)."""
_GESTURE_OPEN = re.compile(r"[\"']?\bgesture\b[\"']?\s*:\s*", re.IGNORECASE)


def gesture_schema(profile: Profile) -> dict[str, Any]:
    """{"Gesture": ...} for the reply schema, or {} when the profile's gesture follows the sentiment."""
    if profile.gesture_field == "library":
        from botson.body.library import bundled

        return {"Gesture": {"type": "string", "enum": sorted(bundled())}}
    if profile.gesture_field == "compose":
        return {"Gesture": composed_schema()}
    return {}


def gesture_tokens(profile: Profile) -> int:
    """Extra reply tokens the Gesture field needs."""
    return {"library": 10, "compose": TOKENS_PER_FRAME * MAX_SCHEMA_FRAMES}.get(profile.gesture_field, 0)


def composed_schema() -> dict[str, Any]:
    """A list of keyframes: each an ms and the joints it moves, integer degrees."""
    frame = {"type": "object", "properties": {"ms": {"type": "integer"}, **{j: {"type": "integer"} for j in JOINTS}},
             "required": ["ms"], "additionalProperties": False}
    return {"type": "array", "items": frame, "minItems": 1, "maxItems": MAX_SCHEMA_FRAMES}


def read_gesture(raw: str) -> str | None:
    """The Gesture field's value once complete: a string as is, anything else as JSON text; None before."""
    opened = _GESTURE_OPEN.search(raw)
    if not opened:
        return None
    try:
        value, _ = json.JSONDecoder().raw_decode(raw, opened.end())
    except ValueError:
        return None
    return value if isinstance(value, str) else json.dumps(value)
