"""The embedded model's KV cache between turns: the conversation is prefilled while the robot speaks, so a
turn's request evaluates only the person's new words; and the prompt-evaluation threads."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import pytest

from botson.brain.brain import Brain
from botson.brain.embedded import prompt_threads_for
from botson.config import ConfigError, load_config
from botson.profile import load_profile

WAIT_S = 60.0
"""Generous: the prefill waits for the model behind other requests on a loaded machine."""


async def _reply(brain: Brain, text: str) -> None:
    """Run one whole reply through the brain (its exchange goes into the history)."""
    async for _event in brain.respond(text):
        pass


async def test_a_reply_is_prefilled_so_the_next_turn_evaluates_only_the_new_words(embedded):
    short = replace(load_profile("botson"), preprompt="You are Botson, a small friendly robot. Reply in one sentence.")
    brain = Brain(short, [embedded], memory="off", cut_replies="marked")  # the heard reply is shown (marked)
    await _reply(brain, "Hello robot, my name is Sam and I like gardening.")
    # What the person heard differs from what the model wrote: the cache alone would miss from there.
    brain.note_interrupted(0, "Hello robot, my name is Sam and I like gardening.",
                           "Hello Sam, it is lovely to meet a gardener like you, what do you grow?", "greeting")
    assert embedded.last_prefill.wait(WAIT_S)
    prefill = embedded.prefilled[-1]
    assert prefill["prompt_n"] > 0  # the heard reply was evaluated then, between turns

    messages = brain.messages_for("Tomatoes.", embedded.context_tokens,  # what the next turn sends
                                  cut_replies=brain.cut_replies_for(embedded))
    assert [d async for d in embedded.stream(messages, None, 4)]  # ends at max_tokens: its timings come
    timings = embedded.timings
    assert timings["cache_n"] >= prefill["cache_n"] + prefill["prompt_n"] - 2
    # "<|im_end|>\n<|im_start|>user\nTomatoes.<|im_end|>\n<|im_start|>assistant\n" and the token or two
    # llama.cpp evaluates again where the prefilled text ended: not the heard reply's 20 words
    assert timings["prompt_n"] <= 16


def test_a_prefill_asked_again_before_it_ran_runs_once(embedded):
    messages = [{"role": "system", "content": "You are a robot."}, {"role": "user", "content": "Hi"}]
    assert embedded.last_prefill.wait(WAIT_S)  # an earlier test's prefill has finished
    before = len(embedded.prefilled)
    with embedded._lock:  # the model is busy: both wait for it
        first = embedded.prefill(messages)
        second = embedded.prefill([*messages, {"role": "assistant", "content": "Hello!"}])
    assert first.wait(WAIT_S) and second.wait(WAIT_S)
    assert len(embedded.prefilled) == before + 1  # the older one was not needed any more


@pytest.mark.parametrize(("requested", "cores", "threads"), [(0, 1, 1), (0, 2, 2), (0, 4, 2), (3, 1, 3), (1, 4, 1)])
def test_prompt_threads_default_to_two_only_with_two_cores(requested, cores, threads):
    assert prompt_threads_for(requested, cores) == threads


def test_prompt_threads_out_of_range_is_refused():
    with pytest.raises(ConfigError, match=r"^brain.prompt_threads = -1: allowed values are 0 \(automatic\) or more$"):
        load_config(overrides={"brain.prompt_threads": -1})


def test_a_prefill_running_at_exit_finishes_before_the_model_is_freed():
    """A prefill is never awaited: the process may end while it runs in the model (it crashed once, SIGSEGV)."""
    code = ("from botson.brain.embedded import EmbeddedBackend\n"
            "backend = EmbeddedBackend()\n"
            "backend.prefill([{'role': 'system', 'content': 'You are a robot. ' * 40}])\n"
            "backend.prefill([{'role': 'system', 'content': 'You are a small robot. ' * 40}])\n"
            "print('exiting')\n")
    for _run in range(2):
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
        assert done.returncode == 0 and "exiting" in done.stdout
