"""API keys never leak: every command runs with a canary key set, and everything it wrote is searched for it.

The model is the fault server, which refuses the key and quotes it back in its
error (as careless servers do), so the key reaches the robot's error path too.
Searched: stdout, stderr, every file under the working folder and Botson's
data folder (logs, SQLite records with their WAL, WAVs, exports), the web
page's HTML, its /api/info and the events its WebSocket sends.

Not run here: `demo` and `bench` (40 s each on this machine; bench talks only to
its own reference model, and demo's record and output are chat's), `study run`
(the robot and record are chat's; its own kill test covers the file), and
`firmware` (no code path of it reads a key variable).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from websockets.sync.client import connect

from botson.reliability.faults import FaultServer

ROOT = Path(__file__).resolve().parents[2]
CANARY = "sk-canary-7d1f0c93b2a54e8e9f11aa55"
KEY_VARIABLES = ("OPENAI_API_KEY", "AZURE_OPENAI_API_KEY", "GOOGLE_SPEECH_KEY", "LAB_MODEL_KEY")
WAIT_S = 90.0
PILOT_STUDY = ROOT / "examples" / "studies" / "paper-pilot.toml"
PILOT_DATA = ROOT / "examples" / "studies" / "paper-pilot-fixture"


@pytest.fixture
def server():
    fault = FaultServer().start()
    fault.fail_next("refuse_key", times=2)
    yield fault
    fault.stop()


@pytest.fixture
def lab(tmp_path: Path, server: FaultServer) -> dict[str, object]:
    """A lab folder with a botson.toml on the fault server and the canary in every key variable."""
    home, work = tmp_path / "home", tmp_path / "work"
    work.mkdir()
    (work / "botson.toml").write_text(
        f'[brain]\nmodel = "{server.base_url}|botson-reference"\nfallback = []\napi_key_env = "LAB_MODEL_KEY"\n'
        f'[voice]\ntts = "espeak"\n[record]\npath = "{work / "log.sqlite"}"\n')
    env = {**os.environ, "BOTSON_HOME": str(home), "PYTHONUNBUFFERED": "1",
           **dict.fromkeys(KEY_VARIABLES, CANARY)}
    return {"home": home, "work": work, "env": env, "written": []}


def botson(lab: dict[str, object], *args: str, stdin: str = "") -> None:
    """Run one command in the lab; keep what it printed."""
    done = subprocess.run([sys.executable, "-m", "botson.cli.main", *args], input=stdin, text=True,
                          capture_output=True, cwd=lab["work"], env=lab["env"], timeout=WAIT_S)  # type: ignore[arg-type]
    lab["written"].append(f"$ botson {' '.join(args)}\n{done.stdout}\n{done.stderr}")  # type: ignore[attr-defined]


def web_page(lab: dict[str, object]) -> None:
    """`botson sim`: a typed turn on the page, then the page, its info and its events are read."""
    process = subprocess.Popen([sys.executable, "-m", "botson.cli.main", "sim", "--no-open", "--port", "0"],
                               cwd=lab["work"], env=lab["env"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,  # type: ignore[arg-type]
                               text=True)
    try:
        url = _page_address(process)
        httpx.post(f"{url}api/say", json={"text": "Hello, are you there?"}, timeout=30)
        texts = [httpx.get(url, timeout=30).text, httpx.get(f"{url}api/info", timeout=30).text]
        with connect(url.replace("http", "ws", 1) + "ws", open_timeout=30) as socket:
            while True:
                texts.append(str(socket.recv(timeout=WAIT_S)))
                if json.loads(texts[-1])["kind"] == "turn_done":
                    break
        lab["written"].append("\n".join(texts))  # type: ignore[attr-defined]
    finally:
        process.send_signal(signal.SIGTERM)
        out, err = process.communicate(timeout=WAIT_S)
        lab["written"].append(out + err)  # type: ignore[attr-defined]


def _page_address(process: subprocess.Popen[str]) -> str:
    """The address `botson sim` prints."""
    assert process.stdout is not None
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        found = re.search(r"the page is at (\S+)", line)
        if found:
            return found.group(1)
    pytest.fail("botson sim never printed its address")


def files_holding(folder: Path, secret: bytes) -> list[str]:
    """Every file under the folder whose bytes contain the secret."""
    return [str(p) for p in folder.rglob("*") if p.is_file() and secret in p.read_bytes()]


def test_no_command_writes_the_key_anywhere(lab: dict[str, object], server: FaultServer) -> None:
    botson(lab, "chat", "--json", stdin="Hello there\nHow are you?\n")
    botson(lab, "doctor")
    botson(lab, "doctor", "--json")
    botson(lab, "brain", "parse", stdin='{"Sentiment": "happy", "Response": "Hi!"}')
    botson(lab, "speak", "Hello there.", "--voice", "espeak", "--out", "hello.wav")
    botson(lab, "soak", "--turns", "3", "--faults", "0.5", "--voice", "espeak", "--out", "soak", "--json")
    botson(lab, "run", "--no-web")  # refused at start here: no audio devices (its loop is chat's and sim's)
    server.fail_next("refuse_key")
    botson(lab, "eval", "brain", "--limit", "1", "--set", "utterances", "--json")
    botson(lab, "study", "validate", str(PILOT_STUDY))
    botson(lab, "study", "report", str(PILOT_STUDY), "--data", str(PILOT_DATA), "--out", "report")
    server.fail_next("refuse_key")
    web_page(lab)
    written = "\n".join(lab["written"])  # type: ignore[arg-type]
    assert "401" in written and "LAB_MODEL_KEY" in written  # the key was refused and that was said
    assert server.refused == [f"Bearer {CANARY}"] * 4  # the key really went out (chat twice, eval, the page)
    assert CANARY not in written
    for folder in (lab["home"], lab["work"]):
        assert files_holding(folder, CANARY.encode()) == []  # type: ignore[arg-type]
    assert list(Path(lab["work"]).glob("log.sqlite*"))  # the record was written (and searched)

