"""Fault tests build a whole robot (botson.reliability.rig) in a temporary folder."""

from __future__ import annotations

from collections.abc import AsyncIterator
from pathlib import Path

import pytest

from botson.reliability.faults import FaultServer
from botson.reliability.rig import Rig, start_rig


@pytest.fixture
async def rig(tmp_path: Path) -> AsyncIterator[Rig]:
    """The robot on the fault server (healthy until told otherwise) with a healthy backup model."""
    built = await start_rig(tmp_path, server=FaultServer(stall_s=5.0),
                            overrides={"brain.stall_timeout_s": 1.0})
    yield built
    await built.close()
