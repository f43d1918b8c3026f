"""The survey as a local web form (127.0.0.1 only): each answer validated and committed when submitted."""

from __future__ import annotations

import asyncio
import html
from collections.abc import Callable
from typing import Any
from urllib.parse import parse_qs

from botson.study.model import Study, SurveyItem

FORM_STYLE = """body{font-family:system-ui,sans-serif;max-width:44rem;margin:2rem auto;padding:0 1rem}
fieldset{border:1px solid #ccc;margin:1rem 0;padding:.8rem}legend{font-weight:600}
.error{color:#b00020}label{margin-right:1rem;display:inline-block}textarea{width:100%;min-height:4rem}"""


def _choices(item: SurveyItem, chosen: str) -> str:
    """Radio buttons for a scaled or choice item, the anchors at the ends."""
    if item.scaled:
        values = [str(n) for n in range(1, item.points + 1)]
        labels = list(values)
        if len(item.anchors) == item.points:
            labels = [f"{v} {a}" for v, a in zip(values, item.anchors, strict=True)]
        else:
            labels[0], labels[-1] = f"1 {item.anchors[0]}", f"{item.points} {item.anchors[-1]}"
    else:
        values = labels = list(item.options)
    return "".join(
        f'<label><input type="radio" name="{html.escape(item.id)}" value="{html.escape(v)}"'
        f'{" checked" if v == chosen else ""}> {html.escape(label)}</label>' for v, label in zip(values, labels, strict=True))


def render_form(study: Study, participant: str, given: dict[str, str], errors: dict[str, str]) -> str:
    """The form page, with earlier answers filled in and errors beside their items."""
    parts = []
    for item in study.items:
        chosen = given.get(item.id, "")
        field = (f'<textarea name="{html.escape(item.id)}">{html.escape(chosen)}</textarea>'
                 if item.kind == "open" else _choices(item, chosen))
        error = f'<p class="error">{html.escape(errors[item.id])}</p>' if item.id in errors else ""
        parts.append(f"<fieldset><legend>{html.escape(item.text)}</legend>{field}{error}</fieldset>")
    return (f"<!doctype html><html lang=en><head><meta charset=utf-8><title>Survey</title>"
            f"<style>{FORM_STYLE}</style></head><body><h1>{html.escape(study.title)}</h1>"
            f"<p>Participant {html.escape(participant)}</p><form method=post>{''.join(parts)}"
            '<button type="submit">Submit</button></form></body></html>')


THANKS_PAGE = ("<!doctype html><html lang=en><meta charset=utf-8><title>Thank you</title>"
               "<body><h1>Thank you!</h1><p>Your answers are saved.</p></body></html>")


class SurveyForm:
    """The web survey of one participant: answers go to save(item, value) as soon as they are valid."""

    def __init__(self, study: Study, participant: str, save: Callable[[str, str], None],
                 given: dict[str, str] | None = None) -> None:
        self.study, self.participant, self.save = study, participant, save
        self.given: dict[str, str] = dict(given or {})
        self.done = asyncio.Event()

    def submit(self, form: dict[str, str]) -> dict[str, str]:
        """Validate and store what was sent; the errors of items still unanswered or invalid."""
        errors: dict[str, str] = {}
        for item in self.study.items:
            raw = form.get(item.id, "").strip()
            if not raw:
                if item.kind != "open" and item.id not in self.given:
                    errors[item.id] = "please answer this question"
                continue
            try:
                value = item.check_answer(raw)
            except ValueError as exc:
                errors[item.id] = str(exc)
                continue
            if self.given.get(item.id) != value:
                self.save(item.id, value)
                self.given[item.id] = value
        if not errors:
            self.done.set()
        return errors

    def app(self) -> Any:
        """The ASGI app: GET shows the form, POST stores the answers and shows errors or thanks."""
        from starlette.applications import Starlette
        from starlette.responses import HTMLResponse
        from starlette.routing import Route

        async def page(request: Any) -> HTMLResponse:
            if request.method == "GET":
                return HTMLResponse(render_form(self.study, self.participant, self.given, {}))
            fields = parse_qs((await request.body()).decode("utf-8"), keep_blank_values=True)
            errors = self.submit({k: v[-1] for k, v in fields.items()})
            if errors:
                return HTMLResponse(render_form(self.study, self.participant, self.given, errors), status_code=400)
            return HTMLResponse(THANKS_PAGE)

        return Starlette(routes=[Route("/", page, methods=["GET", "POST"])])


async def serve_until_done(form: SurveyForm, port: int, say: Callable[[str], None]) -> None:
    """Serve the form on 127.0.0.1:port until every required item is answered."""
    import uvicorn

    server = uvicorn.Server(uvicorn.Config(form.app(), host="127.0.0.1", port=port, log_level="warning"))
    task = asyncio.create_task(server.serve())
    say(f"survey form: open http://127.0.0.1:{port}/ on this machine")
    await form.done.wait()
    server.should_exit = True
    await asyncio.wait_for(task, timeout=10)
