"""brain.model = "auto" as a lab would meet it: the project's reference chat server on loopback, or GGUF files on disk."""

from __future__ import annotations

import os

import pytest

from botson.bench.reference_server import MODEL_NAME, ReferenceServer
from botson.brain.brain import Brain
from botson.brain.discover import describe
from botson.brain.embedded import EmbeddedBackend, bundled_gguf
from botson.brain.factory import make_backends
from botson.brain.gguf_files import find_gguf
from botson.brain.remote import RemoteBackend
from botson.config import BrainConfig
from botson.events import ReplyDone
from botson.profile import load_profile


@pytest.fixture
def model_dir(tmp_path):
    """A lab's model folder: a bigger chat model (the bundled file, renamed), an embedding model, a broken file."""
    models = tmp_path / "models" / "qwen"
    models.mkdir(parents=True)
    real = bundled_gguf()
    os.symlink(real, models / "Qwen2.5-0.5B-Instruct-Q4_K_M.gguf")
    os.symlink(real, tmp_path / "models" / "nomic-embed-text-v1.5.Q8_0.gguf")
    with (tmp_path / "models" / "llama-3-70b-instruct.gguf").open("wb") as broken:  # a failed download, sparse
        broken.write(b"<html>404 not found</html>")
        broken.truncate(2 * real.stat().st_size)
    return tmp_path / "models"


def test_gguf_files_rank_by_size_and_skip_what_cannot_run(model_dir):
    """The broken file is larger but not a GGUF: skipped with why; the embedding model is not listed."""
    found = find_gguf((str(model_dir), "/no/such/folder"), memory_bytes=8 * 10**9)
    lines = describe(found)
    assert [c.model.rsplit("/", 1)[-1] for c in found] == ["llama-3-70b-instruct.gguf",
                                                             "Qwen2.5-0.5B-Instruct-Q4_K_M.gguf"]
    assert lines[0].endswith("on disk: skipped (not a GGUF file)") and lines[1].endswith("on disk: chosen")
    too_small = find_gguf((str(model_dir),), memory_bytes=1000)
    assert all(not c.usable for c in too_small) and "does not fit" in describe(too_small)[1]
    assert describe(too_small)[-1] == "none usable; using the embedded model"


def test_auto_runs_a_gguf_file_on_disk_when_no_server_answers(model_dir, capsys):
    """No server: the file is run in-process first, the bundled model still ends the chain."""
    config = BrainConfig(model="auto", auto_servers=(), auto_model_dirs=(str(model_dir),))
    backends = make_backends(config)
    try:
        assert [type(b) for b in backends] == [EmbeddedBackend, EmbeddedBackend]
        assert backends[0].name == "embedded:Qwen2.5-0.5B-Instruct-Q4_K_M"
        assert backends[-1].name == "embedded:SmolLM2-135M-Instruct.Q4_1"
        assert "on disk: chosen" in capsys.readouterr().err
    finally:
        for backend in backends:
            backend.close()


async def test_auto_finds_the_reference_chat_server_and_talks_to_it(model_dir, capsys):
    """The project's reference server on a free loopback port: auto lists it, chooses it over files, and it answers."""
    with ReferenceServer(ttft_ms=5, tokens_per_s=2000) as server:
        config = BrainConfig(model="auto", auto_servers=(server.base_url,), auto_model_dirs=(str(model_dir),),
                             api_key_env="BOTSON_TEST_NO_KEY")
        backends = make_backends(config)
        try:
            said = capsys.readouterr().err
            assert f"{MODEL_NAME} at {server.base_url}: chosen" in said and "on disk" not in said
            assert isinstance(backends[0], RemoteBackend) and backends[-1].name.startswith("embedded:SmolLM2")
            brain = Brain(load_profile("botson"), backends)
            done = [e async for e in brain.respond("How does rain form?", 1) if isinstance(e, ReplyDone)][-1]
            assert done.model == backends[0].name and done.text
        finally:
            for backend in backends:
                backend.close()
