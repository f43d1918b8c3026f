"""API keys never appear in names, messages or events."""

from __future__ import annotations

from botson.brain.redact import MASK, redact, register_secret
from botson.brain.remote import RemoteBackend, RemoteSettings

SECRET = "az-9f8e7d6c5b4a3f2e1d0c"


def test_registered_secret_is_masked_anywhere():
    """A registered key is replaced wherever it shows up."""
    register_secret(SECRET)
    assert redact(f"failed with key={SECRET}!") == f"failed with key={MASK}!"


def test_key_shaped_strings_are_masked():
    """OpenAI-style keys, bearer tokens and api_key=... are masked even if never registered."""
    text = redact("sk-abcdefghijklmnop Bearer abcdefghijkl12 api_key=qwertyuiop123 api-key: 'zxcvbnmasdf'")
    assert "abcdefghijklmnop" not in text and "abcdefghijkl12" not in text
    assert "qwertyuiop123" not in text and "zxcvbnmasdf" not in text


def test_missing_key_message_names_the_variable(monkeypatch):
    """The one-line message says which variable to set."""
    monkeypatch.delenv("BOTSON_UNSET_KEY", raising=False)
    backend = RemoteBackend(RemoteSettings(model="gpt-4o", key_env="BOTSON_UNSET_KEY"))
    assert "BOTSON_UNSET_KEY" in (backend.missing_key() or "")


def test_credentials_in_a_base_url_stay_out_of_the_name(monkeypatch):
    """user:password in a URL is not shown in the backend's name."""
    monkeypatch.setenv("BOTSON_SET_KEY", SECRET)
    backend = RemoteBackend(RemoteSettings(model="m", key_env="BOTSON_SET_KEY",
                                           base_url="http://bob:hunter2secret@10.0.0.5:8000/v1"))
    assert "hunter2secret" not in backend.name and "10.0.0.5:8000" in backend.name
    assert SECRET not in backend.name and SECRET not in repr(backend.settings)
