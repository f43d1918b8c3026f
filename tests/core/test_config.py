"""botson.toml validation: a typo names itself and the allowed values."""

from importlib import resources

import pytest

from botson.config import load_config
from botson.errors import ConfigError
from botson.profile import load_profile


def test_defaults_without_a_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    config = load_config()
    assert config.profile == "botson"
    assert config.body.uri == "sim://"
    assert config.brain.model == "embedded"


def test_file_values_are_read(tmp_path):
    path = tmp_path / "botson.toml"
    path.write_text('profile = "paper"\n[ears]\nend_silence_ms = 700\n[brain]\nfallback = ["embedded"]\n')
    config = load_config(path)
    assert config.profile == "paper"
    assert config.ears.end_silence_ms == 700
    assert config.brain.fallback == ("embedded",)


def test_unknown_key_names_itself_and_the_allowed_keys(tmp_path):
    path = tmp_path / "botson.toml"
    path.write_text("[ears]\nsilence_ms = 700\n")
    with pytest.raises(ConfigError) as error:
        load_config(path)
    message = str(error.value)
    assert "ears.silence_ms" in message and "end_silence_ms" in message
    assert "\n" not in message


def test_bad_choice_lists_the_allowed_values():
    with pytest.raises(ConfigError, match="ears.stt = 'goggle': allowed values are whisper, google, openai"):
        load_config(overrides={"ears.stt": "goggle"})


def test_wrong_type_is_refused():
    with pytest.raises(ConfigError, match="ears.end_silence_ms"):
        load_config(overrides={"ears.end_silence_ms": "fast"})


def test_invalid_toml_is_one_line(tmp_path):
    path = tmp_path / "botson.toml"
    path.write_text("profile = \n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(path)


def test_missing_config_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "nope.toml")


def test_paper_profile_is_the_seed_preprompt_word_for_word():
    paper = load_profile("paper")
    assert paper.preprompt.startswith("Your name is Botson. You are the brains of a helpful assistant")
    assert paper.preprompt.endswith('{ "Response": "x", "Sentiment": "y"}')
    assert [(s.letter, s.name) for s in paper.sentiments] == [
        ("a", "greeting"), ("b", "happy"), ("c", "sad"), ("d", "serious"), ("e", "dance")]
    assert paper.end_silence_ms == 1000 and paper.voice == "espeak"


def test_unknown_profile_lists_the_builtins():
    with pytest.raises(ConfigError, match="allowed values are .*botson.*paper"):
        load_profile("papr")


def test_profile_file_with_bad_fallback_is_refused(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('name = "x"\npreprompt = "hi"\nfallback_sentiment = "angry"\n'
                    '[[sentiments]]\nletter = "a"\nname = "greeting"\ngesture = "greeting"\n')
    with pytest.raises(ConfigError, match="fallback_sentiment = 'angry': allowed values are greeting"):
        load_profile(str(path))


def test_sentiment_lookup_by_letter_or_name():
    profile = load_profile("paper")
    assert profile.sentiment("B").name == "happy"
    assert profile.sentiment("dance").letter == "e"
    assert profile.sentiment("angry") is None
    assert profile.gesture_for("angry") == "serious"


@pytest.mark.parametrize(("key", "value", "allowed"), [
    ("brain.timeout_s", 0, "more than 0 seconds"),
    ("brain.threads", -3, "1 or more"),
    ("brain.temperature", -1, "0 to 2"),
    ("web.port", 99999, "0 (any free port) to 65535"),
    ("body.seed", 70000, "-1 (random) or 0 to 65535"),
    ("trigger.gpio_pin", 40, "0 to 27 (BCM numbering)"),
    ("ears.pause_snapshot_ms", 300, "20 to 200"),
    ("ears.pause_quiet_db", -5, "0 (off) to 80"),
    ("ears.first_word_after_end_ms", -1, "0 to 2000"),
])
def test_numbers_out_of_range_are_refused(key, value, allowed):
    with pytest.raises(ConfigError) as error:
        load_config(overrides={key: value})
    assert str(error.value) == f"{key} = {value!r}: allowed values are {allowed}"


def test_numbers_in_range_are_kept():
    config = load_config(overrides={"web.port": 0, "body.seed": -1, "brain.temperature": 0, "ears.end_silence_ms": 0,
                                    "ears.pause_snapshot_ms": 120, "ears.pause_quiet_db": 0})
    assert (config.web.port, config.body.seed, config.brain.temperature) == (0, -1, 0.0)
    assert (config.ears.pause_snapshot_ms, config.ears.pause_quiet_db) == (120, 0)


def test_config_that_is_not_utf8_text_is_one_line(tmp_path):
    path = tmp_path / "botson.toml"
    path.write_bytes(b"\xff\xfe[brain]\n")
    with pytest.raises(ConfigError, match="not a text file in UTF-8"):
        load_config(path)


PAPER_PROFILE = resources.files("botson.profiles").joinpath("paper.toml").read_text()


@pytest.mark.parametrize(("old", "new", "message"), [
    ('gesture = "dance"', 'gesture = "moonwalk"', "sentiment 'dance': gesture = 'moonwalk': allowed values are bow, celebrate, dance,"),
    ('letter = "e"', 'letter = "a"', "sentiment letter 'a' is used twice"),
    ('name = "sad"', 'name = "happy"', "sentiment name 'happy' is used twice"),
    ("end_silence_ms = 1000", "end_silence_ms = -5", "end_silence_ms = -5: allowed values are 0 or more"),
])
def test_profile_whose_sentiments_or_numbers_cannot_work_is_refused(tmp_path, old, new, message):
    assert old in PAPER_PROFILE
    path = tmp_path / "p.toml"
    path.write_text(PAPER_PROFILE.replace(old, new, 1))
    with pytest.raises(ConfigError) as error:
        load_profile(str(path))
    assert message in str(error.value) and str(path) in str(error.value)
