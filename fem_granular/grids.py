"""Parameter grids given as text: 'start:stop:step' (stop included when the steps land on
it) or a comma list. Bad text is an InputError (one `error:` line, exit 2)."""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError

MAX_POINTS = 100_000


def parse_grid(text: str, name: str = "K", positive: bool = False) -> np.ndarray:
    """Sorted unique values; all >= 0, or all > 0 with `positive`."""
    try:
        if ":" in text:
            a, b, h = (float(x) for x in text.split(":"))
            if not all(math.isfinite(x) for x in (a, b, h)) or h <= 0 or b < a:
                raise ValueError
            n = int(math.floor((b - a) / h + 1e-9)) + 1
            if n > MAX_POINTS:
                raise ValueError
            values = a + h * np.arange(n)
        else:
            values = np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise InputError(f"bad {name} grid {text!r}: use start:stop:step with step > 0, or a "
                         "comma list") from None
    # 0.1 + 3 * 0.1 and 0.4 must be one point, and print as 0.4.
    values = np.round(values, 12)
    bound_ok = values > 0 if positive else values >= 0
    if values.size == 0 or not np.all(np.isfinite(values)) or not np.all(bound_ok):
        raise InputError(f"bad {name} grid {text!r}: values must be finite and "
                         f"{'> 0' if positive else '>= 0'}")
    return np.unique(values)
