"""`botson firmware build|flash`: memory use printed, and one-line errors for a missing board."""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
from pathlib import Path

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


def test_sim_prints_its_pty_boots_on_open_and_stops_on_ctrl_c(tmp_path: Path) -> None:
    from botson.firmware.build import missing_sim_tools
    from botson.firmware.link import LineLink

    if missing_sim_tools():
        pytest.skip(f"firmware simulator needs: apt-get install {' '.join(missing_sim_tools())}")
    pulses = tmp_path / "pulses.jsonl"
    cli = [sys.executable, "-m", "botson.cli.main", "firmware", "sim", "--pulses", str(pulses)]
    proc = subprocess.Popen(cli, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()
        assert first.startswith("pty: /dev/pts/"), first
        link = LineLink(first.split()[1])
        assert link.wait_banner(15.0).startswith("READY botson-fw")
        assert link.command("POSE 100 90 90 90 90 100 90 90") == "OK pose"
        link.wait_for("DONE pose", 10.0)
        link.close()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(15) == 0
        assert pulses.read_text().startswith('{"t_ms"')
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_sim_stopped_by_sigterm_cleans_up_like_ctrl_c(tmp_path: Path) -> None:
    from botson.firmware.build import missing_sim_tools

    if missing_sim_tools():
        pytest.skip(f"firmware simulator needs: apt-get install {' '.join(missing_sim_tools())}")
    cli = [sys.executable, "-m", "botson.cli.main", "firmware", "sim"]
    proc = subprocess.Popen(cli, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        proc.stdout.readline()
        link = Path(proc.stdout.readline().split()[1])  # "link: /tmp/botson-sim-XXXX/uart0"
        assert link.parent.is_dir()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(15) == 0
        assert not link.parent.exists()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_sim_refuses_a_folder_as_its_eeprom_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["firmware", "sim", "--eeprom", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == (f"botson: error: --eeprom {tmp_path}: is a folder; "
                                               f"name a file, e.g. {tmp_path / 'eeprom.bin'}")
