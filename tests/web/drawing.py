"""Read Botson's drawing back: SVG transforms → servo degrees, by the page's stated conventions.

The page (botson/web/static/robot.js) promises: arms and feet rotate about the
shoulder/ankle by sign * (deg - 90); a leg's sole turns by (deg - 90); the
face slides round the head as translate(60 sin t, 0) scale(cos t, 1) with
t = -(deg - 90): above 90 the robot looks to its right, the viewer's left. This is
the same contract written again from the test's side, so a change to either
shows up here.
"""

from __future__ import annotations

import math
import re
from typing import Any

from botson.body.base import JOINTS

PIVOTS = {"left_arm": (282.0, 200.0), "right_arm": (118.0, 200.0),
          "left_foot": (232.0, 390.0), "right_foot": (168.0, 390.0)}
"""Where each arm and foot turns: the shoulder and the ankle, in SVG units."""
SIGNS = {"left_arm": 1, "right_arm": 1, "left_foot": 1, "right_foot": 1, "left_leg": 1, "right_leg": 1, "neck": -1}
FACE_RADIUS_PX = 60.0
REST_DEG = 90.0
"""Every servo centred."""
NUMBER = r"(-?[\d.]+)"

READ_JOINTS_JS = """() => Object.fromEntries(
  [...document.querySelectorAll('#robot [data-joint]')].map(g => [g.dataset.joint, g.getAttribute('transform')]))"""


def angle_from_transform(joint: str, transform: str) -> float:
    """The servo angle (degrees) a joint's SVG transform shows."""
    if joint == "neck":
        match = re.fullmatch(rf"translate\({NUMBER} 0\) scale\({NUMBER} 1\)", transform)
        assert match, f"neck transform {transform!r}"
        shift_px, squeeze = float(match[1]), float(match[2])
        return REST_DEG + math.degrees(math.atan2(shift_px / FACE_RADIUS_PX, squeeze)) / SIGNS[joint]
    match = re.fullmatch(rf"rotate\({NUMBER}(?: {NUMBER} {NUMBER})?\)", transform)
    assert match, f"{joint} transform {transform!r}"
    if joint in PIVOTS:
        assert (float(match[2]), float(match[3])) == PIVOTS[joint], f"{joint} turns about the wrong point: {transform}"
    return REST_DEG + float(match[1]) / SIGNS[joint]


def drawn_pose(page: Any) -> dict[str, float]:
    """Every joint's angle as the page draws it right now."""
    transforms = page.evaluate(READ_JOINTS_JS)
    assert sorted(transforms) == sorted(JOINTS), f"the drawing has joints {sorted(transforms)}"
    return {joint: angle_from_transform(joint, transforms[joint]) for joint in JOINTS}


def pose_error_deg(drawn: dict[str, float], sent: dict[str, float]) -> float:
    """Largest difference between a drawn and a sent pose, degrees."""
    return max(abs(drawn[joint] - sent[joint]) for joint in JOINTS)
