"""Counterbalancing: the condition orders a method gives, and the checks that an order list keeps balance."""

from __future__ import annotations

import itertools
from collections import Counter

Order = tuple[str, ...]


def williams_square(names: list[str]) -> list[Order]:
    """A balanced Latin square (Williams design): each condition once per position, each follows each equally."""
    n = len(names)
    first = [0]
    low, high = 1, n - 1
    while len(first) < n:
        first.append(low)
        low += 1
        if len(first) < n:
            first.append(high)
            high -= 1
    rows = [tuple(names[(i + shift) % n] for i in first) for shift in range(n)]
    if n % 2:
        rows += [tuple(reversed(row)) for row in rows]
    return rows


def default_orders(method: str, names: list[str]) -> list[Order]:
    """The orders a method gives when the study file lists none."""
    if method == "balanced":
        return list(itertools.permutations(names))
    if method == "latin-square":
        return williams_square(names)
    return [tuple(names)]


def order_problem(order: Order, names: list[str]) -> str:
    """Why an order is not a permutation of the conditions ('' if it is)."""
    unknown = [n for n in order if n not in names]
    if unknown:
        return f"condition '{unknown[0]}' is not defined; defined: {', '.join(names)}"
    repeated = [n for n, k in Counter(order).items() if k > 1]
    if repeated:
        return f"order {list(order)} has '{repeated[0]}' twice; each condition comes once"
    missing = [n for n in names if n not in order]
    if missing:
        return f"order {list(order)} leaves out '{missing[0]}'; each order has every condition"
    return ""


def balance_problem(orders: list[Order], names: list[str]) -> str:
    """Why the orders don't put every condition in every position equally often ('' if they do)."""
    for position in range(len(names)):
        counts = Counter(order[position] for order in orders)
        tally = [counts.get(n, 0) for n in names]
        if len(set(tally)) > 1:
            shown = ", ".join(f"{n} {k}x" for n, k in zip(names, tally, strict=True))
            return f"orders are not balanced: position {position + 1} has {shown}"
    return ""


def split_problem(participants: int, orders: list[Order]) -> str:
    """Why the planned participants can't be dealt evenly over the orders ('' if they can)."""
    if participants and participants % len(orders):
        per = [participants // len(orders) + (i < participants % len(orders)) for i in range(len(orders))]
        return (f"{participants} participants can't be split evenly over {len(orders)} orders "
                f"({' and '.join(map(str, per))}); plan a multiple of {len(orders)}")
    return ""
