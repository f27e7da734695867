"""Comma-separated lists of names given to an option (`--controllers a,b`, `--gains k_x,k_y`):
parsed and checked alike, with one-line errors that name the option."""

from __future__ import annotations

from collections.abc import Callable

from syntrack.errors import UserError


def parse_names(text: str, option: str, expected: str, noun: str,
                refusal: Callable[[str], str | None]) -> list[str]:
    """`a, b,...` -> [a, b, ...], stripped, empty entries dropped, in the given order.

    Raises UserError `OPTION: ...` when no name is left ("expected a comma-separated list of
    `expected`"), for the first name that `refusal` refuses (it returns why, as the rest of
    the sentence "NAME ...", or None for a known name) and when a name is listed twice ("a
    `noun` is listed twice").
    """
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise UserError(f"{option}: expected a comma-separated list of {expected}")
    for n in names:
        why = refusal(n)
        if why is not None:
            raise UserError(f"{option}: {n!r} {why}")
    if len(set(names)) != len(names):
        raise UserError(f"{option}: a {noun} is listed twice")
    return names
