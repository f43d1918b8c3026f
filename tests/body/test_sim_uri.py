"""sim://?time_scale=X: a simulated body that plays faster than real time (tests, scripted study runs)."""

from __future__ import annotations

import pytest

from botson.body.factory import check_uri, make_body
from botson.body.sim import SimBody
from botson.errors import ConfigError
from botson.events import EventBus


def test_time_scale_in_the_uri_sets_the_sim_bodys_clock() -> None:
    body = make_body("sim://?time_scale=0.2", EventBus())
    assert isinstance(body, SimBody) and body.time_scale == 0.2
    assert make_body("sim://", EventBus()).time_scale == 1.0  # type: ignore[attr-defined]
    assert check_uri("sim://?time_scale=0.5") == "sim"


@pytest.mark.parametrize("value", ["0", "-1", "fast", "11"])
def test_a_bad_time_scale_is_one_line_naming_the_allowed_range(value: str) -> None:
    with pytest.raises(ConfigError, match=f"time_scale must be a number above 0 and at most 10, got '{value}'"):
        check_uri(f"sim://?time_scale={value}")
