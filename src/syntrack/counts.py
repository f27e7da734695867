"""Counts in words, singular or plural as the count asks: "1 run", "2 runs", "1,000 runs"."""

from __future__ import annotations


def counted(n: int, noun: str, plural: str | None = None, fmt: str = "") -> str:
    """`n noun`, the noun plural unless n == 1 (`plural`: default noun + "s"); `fmt`: the
    number's format spec ("," for thousands separators)."""
    return f"{n:{fmt}} {noun if n == 1 else plural or noun + 's'}"
