"""API keys never leak: every command runs with a canary key set, and everything it wrote is searched for it.

The model is the fault server, which refuses the key and quotes it back in its
error (as careless servers do), so the key reaches the robot's error path too.
Searched: stdout, stderr, every file under the working folder and Botson's
data folder (logs, SQLite records with their WAL, WAVs, exports), the web
page's HTML, its /api/info and the events its WebSocket sends.

`demo` (stopped by SIGTERM after its first turn), `bench` (one turn, no idle
measurement), `study run` (a scripted, typed session of one line a condition,
the survey answered) and the firmware path (`chat` on the firmware in simavr)
run in the background, beside the others, on a second fault server that
refuses every request: they mostly wait (the fake mic and speaker play in real
time), so they add little to the test's time.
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
STUDY_SCRIPT = """
[conditions.botson]
lines = ["Hi Botson, can you help me?"]
[conditions.voice-only]
lines = ["Is three down LATE?"]
[survey]
helpful_voice = 4
helpful_botson = 3
trust_preference = 3
gestures_engagement = 4
comfort = 4
more_fun = "botson"
liked = "The gestures."
"""
"""A participant with one line for each agent and every survey answer."""


def refusing_server(times: int):
    """A fault server that refuses the key (and quotes it back) the next `times` requests."""
    fault = FaultServer().start()
    fault.fail_next("refuse_key", times=times)
    yield fault
    fault.stop()


@pytest.fixture
def server():
    """The foreground commands' model: it refuses the key twice (chat's first turns), then when told."""
    yield from refusing_server(2)


@pytest.fixture
def side_server():
    """The background commands' model: it refuses every request."""
    yield from refusing_server(1000)


@pytest.fixture
def lab(tmp_path: Path, server: FaultServer) -> dict[str, object]:
    """A lab folder with a botson.toml on the fault server and the canary in every key variable."""
    home, work, logs = tmp_path / "home", tmp_path / "work", tmp_path / "logs"
    work.mkdir()
    logs.mkdir()
    (work / "botson.toml").write_text(
        f'[brain]\nmodel = "{server.base_url}|botson-reference"\nfallback = []\napi_key_env = "LAB_MODEL_KEY"\n'
        f'[voice]\ntts = "espeak"\n[record]\npath = "{work / "log.sqlite"}"\n')
    env = {**os.environ, "BOTSON_HOME": str(home), "PYTHONUNBUFFERED": "1",
           **dict.fromkeys(KEY_VARIABLES, CANARY)}
    return {"home": home, "work": work, "logs": logs, "env": env, "written": []}


def side_config(lab: dict[str, object], name: str, server: FaultServer) -> str:
    """A config file for one background command: its own record, the model on the given server."""
    work = Path(lab["work"])  # type: ignore[arg-type]
    (work / f"{name}.toml").write_text(
        f'[brain]\nmodel = "{server.base_url}|botson-reference"\nfallback = []\napi_key_env = "LAB_MODEL_KEY"\n'
        f'[voice]\ntts = "espeak"\n[record]\npath = "{work / (name + ".sqlite")}"\n')
    return str(work / f"{name}.toml")


def study_files(lab: dict[str, object], server: FaultServer) -> tuple[str, str]:
    """The pilot study with both agents on the server (quick profile, voice and body), and a one-line script."""
    work = Path(lab["work"])  # type: ignore[arg-type]
    text = PILOT_STUDY.read_text().replace('model = "embedded"', f'model = "{server.base_url}|botson-reference"')
    text = text.replace('profile = "paper"', 'profile = "botson"').replace('voice = "piper"', 'voice = "espeak"')
    (work / "study.toml").write_text(text.replace('body = "sim://"', 'body = "sim://?time_scale=0.2"'))
    (work / "script.toml").write_text(STUDY_SCRIPT)
    return str(work / "study.toml"), str(work / "script.toml")


def start(lab: dict[str, object], name: str, *args: str, stdin: str = "") -> subprocess.Popen[str]:
    """Start one command in the background; what it prints goes to a file outside the searched folders."""
    log = open(Path(lab["logs"]) / f"{name}.txt", "w+")  # type: ignore[arg-type]  # noqa: SIM115
    process = subprocess.Popen([sys.executable, "-m", "botson.cli.main", *args], stdin=subprocess.PIPE,
                               stdout=log, stderr=subprocess.STDOUT, text=True, cwd=lab["work"],  # type: ignore[arg-type]
                               env=lab["env"])  # type: ignore[arg-type]
    assert process.stdin is not None
    process.stdin.write(stdin)
    process.stdin.close()
    return process


def printed(lab: dict[str, object], name: str) -> str:
    """What a background command has printed so far."""
    return (Path(lab["logs"]) / f"{name}.txt").read_text()  # type: ignore[arg-type]


def stop_after(lab: dict[str, object], name: str, process: subprocess.Popen[str], text: str) -> None:
    """SIGTERM once the command has printed text (or has ended), then keep what it printed."""
    deadline = time.monotonic() + WAIT_S
    while text not in printed(lab, name) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    process.send_signal(signal.SIGTERM)
    finish(lab, name, process)


def finish(lab: dict[str, object], name: str, process: subprocess.Popen[str]) -> None:
    """Wait for a background command; keep what it printed."""
    process.wait(timeout=WAIT_S)
    lab["written"].append(f"$ botson {name} (exit {process.returncode})\n{printed(lab, name)}")  # type: ignore[attr-defined]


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


def test_no_command_writes_the_key_anywhere(lab: dict[str, object], server: FaultServer,
                                           side_server: FaultServer) -> None:
    study, script = study_files(lab, side_server)
    background = {
        "demo": start(lab, "demo", "demo", "--config", side_config(lab, "demo", side_server)),
        "bench": start(lab, "bench", "bench", "--turns", "1", "--idle-s", "0", "--streaming-only", "--json"),
        "study run": start(lab, "study run", "study", "run", study, "--participant", "P01", "--script", script,
                           "--text", "--data", "study-data", "--config", side_config(lab, "study-agent", side_server)),
        "firmware": start(lab, "firmware", "chat", "--body", "firmware-sim://", "--json",
                          "--config", side_config(lab, "firmware", side_server), stdin="Hello there\n"),
    }
    botson(lab, "chat", "--json", stdin="Hello there\nHow are you?\n")
    botson(lab, "doctor")
    botson(lab, "doctor", "--json")
    botson(lab, "brain", "parse", stdin='{"Sentiment": "happy", "Response": "Hi!"}')
    botson(lab, "speak", "Hello there.", "--voice", "espeak", "--out", "hello.wav")
    botson(lab, "soak", "--turns", "3", "--faults", "0.5", "--voice", "espeak", "--out", "soak", "--json")
    stop_after(lab, "demo", background.pop("demo"), "Botson:")  # one turn is enough (the rest repeat it)
    assert "stopped (SIGTERM)" in printed(lab, "demo") or "Replies written" in printed(lab, "demo")
    botson(lab, "run", "--no-web")  # refused at start here: no audio devices (its loop is chat's and sim's)
    server.fail_next("refuse_key")
    botson(lab, "eval", "brain", "--limit", "1", "--set", "utterances", "--json")
    botson(lab, "study", "validate", str(PILOT_STUDY))
    botson(lab, "study", "report", str(PILOT_STUDY), "--data", str(PILOT_DATA), "--out", "report")
    server.fail_next("refuse_key")
    web_page(lab)
    for name, process in background.items():
        finish(lab, name, process)
        assert process.returncode == 0, printed(lab, name)
    written = "\n".join(lab["written"])  # type: ignore[arg-type]
    assert "401" in written and "LAB_MODEL_KEY" in written  # the key was refused and that was said
    assert server.refused == [f"Bearer {CANARY}"] * 4  # the key really went out (chat twice, eval, the page)
    assert len(side_server.refused) >= 4 and set(side_server.refused) == {f"Bearer {CANARY}"}  # and there
    assert "survey" in printed(lab, "study run") and "first_audio" in printed(lab, "bench")  # they ran whole
    assert CANARY not in written
    for folder in (lab["home"], lab["work"]):
        assert files_holding(folder, CANARY.encode()) == []  # type: ignore[arg-type]
    assert list(Path(lab["work"]).glob("log.sqlite*"))  # the record was written (and searched)

