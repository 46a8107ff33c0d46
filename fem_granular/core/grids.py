"""Parameter grids given as text: 'start:stop:step' (stop included when the steps land on
it) or a comma list. Bad text is an InputError (one `error:` line, exit 2)."""

from __future__ import annotations

import math

import numpy as np

from fem_granular.core.errors import InputError

MAX_POINTS = 100_000


def parse_grid(text: str, name: str = "K", positive: bool = False, maximum: float = math.inf,
               max_points: int = MAX_POINTS) -> np.ndarray:
    """Sorted unique values; all >= 0, or all > 0 with `positive`; at most `maximum`, and at
    most `max_points` of them (checked before any array is made)."""
    try:
        if ":" in text:
            a, b, h = (float(x) for x in text.split(":"))
            if not all(math.isfinite(x) for x in (a, b, h)) or h <= 0 or b < a:
                raise ValueError
            n = int(math.floor((b - a) / h + 1e-9)) + 1
            if n > max_points:
                raise OverflowError
            # a + k h in floating point: 0.1 + 3 * 0.1 and 0.4 must be one point, and print
            # as 0.4, so range points keep 12 significant digits (listed values stay exact).
            values = np.array([float(f"{x:.12g}") for x in a + h * np.arange(n)])
        else:
            values = np.array([float(x) for x in text.split(",")])
    except OverflowError:  # too many points: said as such, before any array is made
        values = None
    except ValueError:
        raise InputError(f"bad {name} grid {text!r}: use start:stop:step with step > 0, or a "
                         "comma list") from None
    if values is None or values.size > max_points:
        raise InputError(f"bad {name} grid {text!r}: more than {max_points:,} points (the cap, "
                         "fem_granular/budget.py)")
    low = "> 0" if positive else ">= 0"
    bound_ok = values > 0 if positive else values >= 0
    if values.size == 0 or not np.all(np.isfinite(values)) or not np.all(bound_ok):
        raise InputError(f"bad {name} grid {text!r}: values must be finite and {low}")
    if np.any(values > maximum):
        raise InputError(f"bad {name} grid {text!r}: values must be {low} and at most "
                         f"{maximum:g}")
    return np.unique(values)
