"""The CLI as a user meets it: real processes, real output, one-line errors."""

import json
import os
import subprocess
import sys

import pytest


def botson(*args: str, stdin: str = "", cwd=None, env_extra=None, timeout=240):
    env = {**os.environ, **(env_extra or {})}
    return subprocess.run([sys.executable, "-m", "botson.cli.main", *args], input=stdin, text=True,
                          capture_output=True, timeout=timeout, cwd=cwd, env=env)


def test_help_lists_the_commands():
    out = botson("--help").stdout
    for command in ("demo", "chat", "run", "doctor"):
        assert command in out


@pytest.mark.slow
def test_piped_chat_prints_one_json_object_per_turn(tmp_path):
    done = botson("chat", "--json", stdin="Hello\nHow are you?\n", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    turns = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert [t["transcript"] for t in turns] == ["Hello", "How are you?"]
    for turn in turns:
        assert turn["reply"] and turn["sentiment"] in ("greeting", "happy", "sad", "serious", "dance")
        assert "first_token" in turn["timings_ms"]


def test_config_typo_is_one_line_and_non_zero(tmp_path):
    (tmp_path / "botson.toml").write_text("[voice]\ntts = \"espek\"\n")
    done = botson("chat", cwd=tmp_path, stdin="hi\n")
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0
    assert "voice.tts = 'espek'" in done.stderr and "espeak" in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("where", ["before", "after"])
def test_config_is_read_before_or_after_the_sub_command(tmp_path, where):
    lab = tmp_path / "lab.toml"
    lab.write_text("[brain]\nbackend = \"gpt5\"\n")
    args = ["--config", str(lab), "chat"] if where == "before" else ["chat", "--config", str(lab)]
    done = botson(*args, stdin="hi\n")
    assert done.returncode == 2 and "unknown key 'brain.backend'" in done.stderr and "model" in done.stderr


def test_unknown_profile_is_one_line(tmp_path):
    done = botson("chat", "--profile", "papr", cwd=tmp_path, stdin="hi\n")
    assert done.returncode == 2 and "papr" in done.stderr and "paper" in done.stderr
    assert "Traceback" not in done.stderr


def test_run_without_audio_devices_says_which_is_missing(tmp_path):
    done = botson("run", cwd=tmp_path)
    assert done.returncode != 0
    assert "microphone" in done.stderr and "speaker" in done.stderr
    assert "Traceback" not in done.stderr


def test_unwritable_log_path_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    (tmp_path / "botson.toml").write_text(f'[record]\npath = "{blocker}/log.sqlite"\n')
    done = botson("chat", cwd=tmp_path, stdin="hi\n")
    assert done.returncode == 2 and "record.path" in done.stderr
    assert "Traceback" not in done.stderr


def test_doctor_reports_models_and_keys_without_values(tmp_path):
    done = botson("doctor", "--json", cwd=tmp_path, env_extra={"OPENAI_API_KEY": "sk-secret-value-123"})
    findings = json.loads(done.stdout)["findings"]
    by_what = {f["what"]: f for f in findings}
    assert by_what["model LLM SmolLM2-135M-Instruct"]["status"] == "ok"
    assert by_what["env OPENAI_API_KEY"]["detail"] == "set"
    assert "sk-secret-value-123" not in done.stdout + done.stderr


@pytest.mark.slow
def test_demo_json_has_every_turn(tmp_path):
    done = botson("demo", "--json", "--out", str(tmp_path / "replies"), cwd=tmp_path, timeout=400)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert len(report["turns"]) >= 3
    # the last exchange: the person asks for a story and talks over the reply; what they said is answered
    # (the small model's reply may be over before they start: then it is an ordinary next turn)
    assert "joke" in report["turns"][-1]["transcript"].lower() and report["turns"][-1]["reply"]
    for turn in report["turns"]:
        assert set(turn) >= {"transcript", "reply", "sentiment", "gesture", "audio_path", "timings_ms"}
        assert turn["interrupted"] or os.path.getsize(turn["audio_path"]) > 8000
        assert set(turn["timings_ms"]) >= {"speech_end_detected", "transcript_ready", "first_token",
                                          "sentiment_known", "first_audio", "turn_done"}


@pytest.mark.parametrize("command", [["chat"], ["demo"], ["sim", "--no-open", "--port", "0"]])
def test_unusable_out_folder_is_refused_before_any_turn(tmp_path, command):
    (tmp_path / "a-file").write_text("")
    done = botson(*command, "--out", str(tmp_path / "a-file"), cwd=tmp_path, stdin="hi\n",
                  env_extra={"BOTSON_HOME": str(tmp_path / "home")}, timeout=60)
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert done.stderr.strip() == f"botson: error: --out {tmp_path / 'a-file'}: is a file, not a folder; choose a folder"


def test_study_report_out_that_cannot_be_created_is_one_line(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    done = botson("study", "report", "examples/studies/paper-pilot.toml", "--data",
                  "examples/studies/paper-pilot-fixture", "--out", str(blocker / "report"),
                  cwd=os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), timeout=60)
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert "cannot write files in this folder" in done.stderr and done.stderr.strip().count("\n") == 0


def test_doctor_does_not_call_a_bad_body_or_model_ok(tmp_path):
    (tmp_path / "botson.toml").write_text('[body]\nuri = "bogus://x"\n')
    done = botson("doctor", cwd=tmp_path)
    assert done.returncode == 1
    assert "[missing] config: botson.toml: body.uri = 'bogus://x': allowed values are sim://" in done.stdout
    (tmp_path / "botson.toml").write_text('[brain]\nfallback = ["gpt4"]\n')
    assert "brain.fallback[0] = 'gpt4': allowed values are embedded" in botson("doctor", cwd=tmp_path).stdout


def test_output_piped_into_head_is_no_traceback(tmp_path):
    done = subprocess.run(f"{sys.executable} -m botson.cli.main doctor | head -1", shell=True, text=True,
                          capture_output=True, cwd=tmp_path, timeout=60)
    assert "Traceback" not in done.stderr and done.stdout.count("\n") == 1


def test_speak_to_an_unwritable_path_is_one_line(tmp_path):
    done = botson("speak", "hello", "--voice", "espeak", "--out", "/proc/botson.wav", cwd=tmp_path)
    assert done.returncode == 2 and "cannot write the WAV file /proc/botson.wav" in done.stderr
    assert "Traceback" not in done.stderr


def test_listen_to_an_empty_wav_says_how_to_fix_it(tmp_path):
    empty = tmp_path / "empty.wav"
    empty.write_bytes(b"")
    done = botson("listen", "--wav", str(empty), "--json", cwd=tmp_path)
    assert done.returncode == 2 and "not a readable PCM WAV file" in done.stderr and "sox" in done.stderr
    assert "()" not in done.stderr and "Traceback" not in done.stderr
