"""A study's design as short lines for the terminal."""

from __future__ import annotations

from botson.study.model import Study


def design_lines(study: Study) -> list[str]:
    """What `botson study validate` prints: conditions, orders, task, survey."""
    balance = study.counterbalancing
    lines = [f"{study.path.name}: ok: {study.title}",
             f"task: {study.task.name}, {study.task.time_limit_s:g} s per condition"]
    for c in study.conditions:
        lines.append(f"condition {c.name}: profile {c.profile}, model {c.model or '(config)'}, "
                     f"voice {c.voice or '(profile)'}, body {c.body}, gestures {c.gesture_mode}"
                     + (f", trigger {c.trigger}" if c.trigger else "") + (f", duplex {c.duplex}" if c.duplex else ""))
    lines.append(f"counterbalancing: {balance.method}, {len(balance.orders)} orders"
                 + (f", {balance.participants} participants planned" if balance.participants else ""))
    planned = [f"P{k:02d}" for k in range(1, balance.participants + 1)]
    for n, order in enumerate(balance.orders, start=1):
        who = [p for p in planned if study.order_for(p) == order]
        lines.append(f"  order {n}: {' -> '.join(order)}" + (f"  ({', '.join(who)})" if who else ""))
    kinds = [i.kind for i in study.items]
    lines.append(f"survey: {len(kinds)} items ({', '.join(f'{kinds.count(k)} {k}' for k in dict.fromkeys(kinds))})")
    lines.append(f"audio kept: {'yes' if study.keep_audio else 'no'}; camera frames kept: "
                 f"{'yes' if study.keep_frames else 'no'}; data: {study.data_path()}")
    return lines
