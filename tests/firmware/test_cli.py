"""`botson firmware build|flash`: memory use printed, and one-line errors for a missing board."""

from __future__ import annotations

import shutil

import pytest

from botson.cli.main import main
from botson.firmware.build import missing_build_tools


def test_build_prints_flash_and_ram_use(capsys: pytest.CaptureFixture[str]) -> None:
    if missing_build_tools():
        pytest.skip(f"firmware build needs: apt-get install {' '.join(missing_build_tools())}")
    assert main(["firmware", "build"]) == 0
    out = capsys.readouterr().out
    assert "flash:" in out and "% of 32768" in out
    assert "ram:" in out and "% of 2048" in out


def test_flash_to_a_missing_port_is_a_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    if missing_build_tools():
        pytest.skip(f"firmware build needs: apt-get install {' '.join(missing_build_tools())}")
    assert main(["firmware", "flash", "--port", "/dev/botson-no-such-port"]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    expected = "/dev/botson-no-such-port not found" if shutil.which("avrdude") else "avrdude not found"
    assert expected in err
