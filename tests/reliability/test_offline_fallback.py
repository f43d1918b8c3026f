"""The default deployment's fallback: the cloud model is down and the offline model in llama.cpp answers."""

from __future__ import annotations

from pathlib import Path

from botson.reliability.rig import start_rig


async def test_endpoint_down_with_the_default_offline_fallback(tmp_path: Path) -> None:
    rig = await start_rig(tmp_path, fallback="embedded")
    try:
        rig.server.stop()
        result = await rig.say("Hello, how are you?")
        assert rig.heard(1) and result.reply
        assert rig.recorder.turns()[-1]["model"].startswith("embedded")
    finally:
        await rig.close()
