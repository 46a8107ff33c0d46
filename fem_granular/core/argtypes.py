"""argparse types shared by the CLI and the library's own scripts (e.g. the periodic check's
subprocess): a bad value is an argparse error, which the CLI turns into one `error:` line."""

from __future__ import annotations

import argparse
import math

from fem_granular.core.errors import InputError


def finite_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return x


def bounded_int(lo: int, hi: int):
    """An integer type for argparse within [lo, hi] (upper bounds keep any input finite in
    time and memory)."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"must be an integer from {lo} to {hi}: {text!r}")
        return n

    parse.__name__ = "integer"
    return parse


positive_int = bounded_int(1, 100_000)


def integer(text: str) -> int:
    """Any integer; its range is checked where it is used (e.g. Resolution)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def _checked_float(check):
    """A finite float that also passes `check` (a budget check raising InputError)."""

    def parse(text: str) -> float:
        x = finite_float(text)
        try:
            check(x)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return x

    return parse


def wavenumber(text: str) -> float:
    """A wavenumber in [0, budget.MAX_WAVENUMBER]."""
    from fem_granular.core.budget import check_wavenumber

    return _checked_float(check_wavenumber)(text)


def target_float(text: str) -> float:
    """A shift target within budget.MAX_TARGET."""
    from fem_granular.core.budget import check_target

    return _checked_float(check_target)(text)


def unit_list(text: str) -> list[float]:
    """Comma-separated heights Y in [0, 1]."""
    out = []
    for item in text.split(","):
        x = finite_float(item.strip())
        if not 0.0 <= x <= 1.0:
            raise argparse.ArgumentTypeError(f"height {float(x)!r} is outside [0, 1]")
        out.append(x)
    if not out:
        raise argparse.ArgumentTypeError("empty list")
    return out


