"""Shared fixtures: the embedded model, loaded once per test module."""

from __future__ import annotations

import pytest

from botson.brain.embedded import EmbeddedBackend


@pytest.fixture(scope="module")
def embedded():
    """SmolLM2-135M in-process (about 0.4 s to load), seeded for repeatable replies."""
    backend = EmbeddedBackend(seed=7, temperature=0.2)
    yield backend
    backend.close()


@pytest.fixture(scope="module")
def llama_url():
    """xllamacpp's server listening on 127.0.0.1 (a free port), serving SmolLM2-135M."""
    import xllamacpp

    from botson.brain.embedded import _quiet_stderr, bundled_gguf, release_server

    params = xllamacpp.CommonParams()
    params.model.path = str(bundled_gguf())
    params.n_ctx = 2048
    params.n_parallel = 1
    params.verbosity = -1
    params.hostnames = ["127.0.0.1"]
    params.sampling.seed = 11
    params.cpuparams.n_threads = 1  # see BrainConfig.threads
    params.cpuparams_batch.n_threads = 1
    with _quiet_stderr():
        server = xllamacpp.Server(params)
    address = server.listening_address
    holder = [server]
    del server
    assert address.startswith("http://127.0.0.1:")
    yield f"{address}/v1"
    assert release_server(holder).wait(60)  # freed on the reaper thread (see release_server)
