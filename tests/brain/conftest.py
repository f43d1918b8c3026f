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
