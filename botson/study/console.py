"""The experimenter's terminal: lines from stdin without blocking the event loop, and the survey prompts."""

from __future__ import annotations

import asyncio
import sys
import threading
from collections.abc import Callable

from botson.study.model import SurveyItem


class Console:
    """Prints to stdout; reads stdin lines on one background thread so a timeout never loses a line."""

    def __init__(self, write: Callable[[str], None] | None = None) -> None:
        self.write = write or (lambda text: print(text, flush=True))
        self._lines: asyncio.Queue[str | None] | None = None
        self.at_eof = False
        """True once stdin has ended."""

    def _start(self) -> asyncio.Queue[str | None]:
        """Start the reader thread once, feeding a queue on the running loop."""
        if self._lines is None:
            loop = asyncio.get_running_loop()
            queue: asyncio.Queue[str | None] = asyncio.Queue()

            def pump() -> None:
                for line in sys.stdin:
                    loop.call_soon_threadsafe(queue.put_nowait, line.rstrip("\n"))
                loop.call_soon_threadsafe(queue.put_nowait, None)

            threading.Thread(target=pump, name="study-stdin", daemon=True).start()
            self._lines = queue
        return self._lines

    async def read_line(self, prompt: str = "", timeout_s: float | None = None) -> str | None:
        """The next line typed; None at end of input or when the timeout passes."""
        if prompt:
            print(prompt, end="", flush=True)
        queue = self._start()
        try:
            line = await asyncio.wait_for(queue.get(), timeout=timeout_s)
        except TimeoutError:
            return None
        self.at_eof = self.at_eof or line is None
        return line


def item_prompt(item: SurveyItem) -> str:
    """The question as shown in the terminal, with its scale or options."""
    if item.scaled:
        if len(item.anchors) == item.points:
            scale = ", ".join(f"{n} = {a}" for n, a in enumerate(item.anchors, start=1))
        else:
            scale = f"1 = {item.anchors[0]} ... {item.points} = {item.anchors[-1]}"
        return f"{item.text}\n  ({scale})\n> "
    if item.kind == "choice":
        options = ", ".join(f"{n} = {o}" for n, o in enumerate(item.options, start=1))
        return f"{item.text}\n  ({options})\n> "
    return f"{item.text}\n  (free text; Enter to skip)\n> "


async def ask_item(item: SurveyItem, next_answer: Callable[[str], object],
                   say: Callable[[str], None]) -> str:
    """Ask until the answer is valid (re-asking with the rule on bad input); the normalised answer."""
    while True:
        raw = next_answer(item_prompt(item))
        if asyncio.iscoroutine(raw):
            raw = await raw
        if raw is None:
            raise EOFError(f"no answer for survey item '{item.id}'")
        try:
            return item.check_answer(str(raw))
        except ValueError as exc:
            say(f"  '{raw}' is not a valid answer: {exc}")
