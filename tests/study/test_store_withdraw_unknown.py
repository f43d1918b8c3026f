"""Withdrawing an ID that has no data warns instead of claiming success."""

import subprocess
import sys
from pathlib import Path

STUDY = Path(__file__).resolve().parents[2] / "examples" / "studies" / "paper-pilot.toml"


def test_withdraw_unknown_participant_warns_and_exits_non_zero(tmp_path):
    done = subprocess.run([sys.executable, "-m", "botson.cli.main", "study", "withdraw", str(STUDY),
                           "--participant", "P42", "--data", str(tmp_path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    assert "no data for P42" in done.stderr and "Traceback" not in done.stderr
