"""Recursion without the Python stack: tree walks written as generators run here on a list.

A scene tree may be 10,000 nodes deep (a chain of blends an artist linked one by one), far
beyond Python's recursion limit. A walk that would call itself on a child instead yields the
call's arguments; `run` evaluates that call the same way and sends its result back, so the
code reads like the recursion it replaces. Pure Python."""

from __future__ import annotations

from collections.abc import Callable, Generator
from typing import Any

Walk = Callable[..., Generator[tuple, Any, Any]]


def run(walk: Walk, *args: Any) -> Any:
    """walk(*args) where `value = yield (child args)` stands for `value = walk(*child args)`.
    An exception raised in a call reaches its caller's `yield`, as it would in recursion."""
    stack = [walk(*args)]
    value: Any = None
    error: BaseException | None = None
    while True:
        top = stack[-1]
        try:
            request = top.throw(error) if error is not None else top.send(value)
        except StopIteration as done:
            stack.pop()
            value, error = done.value, None
            if not stack:
                return value
            continue
        except Exception as raised:
            stack.pop()
            if not stack:
                raise
            value, error = None, raised
            continue
        stack.append(walk(*request))
        value = None
