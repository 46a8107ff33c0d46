"""The convergence rule of the sweeps (`neutral`, `diagram`): nothing is reported from a chief
whose error estimate misses the search's accuracy (atol + rtol |Omega| of its Spectrum, the
flag Chief.converged), as `eig` reports nothing from an unconverged eigenvalue."""

from __future__ import annotations

from fem_granular.core import SolverError


class UnconvergedChiefs(SolverError):
    """Chiefs that decide a neutral line's result miss the search's accuracy."""


def unconverged_events(scan, crossings, mode_changes) -> list[str]:
    """Where a Q_t line's result rests on a chief that is not converged (its error estimate
    above the spectrum's atol + rtol |Omega|): the dominant chief at a bracketing point (its
    sign and set place the brackets), the chief at a crossing, the chiefs at a mode change.
    One short description per place, in increasing Q_t."""
    found = []
    for c in scan:
        dom = c.dominant
        if dom is not None and not dom.converged:
            found.append((c.Qt, f"the dominant {dom.set} chief at Q_t = {c.Qt:g} (error "
                                f"estimate {dom.error_estimate:.2g})"))
    for x in crossings:
        if not x.converged:
            found.append((x.Qt, f"the {x.set} chief at its crossing Q_t = {x.Qt:.6g} (error "
                                f"estimate {x.error_estimate:.2g})"))
    for m in mode_changes:
        if not m.converged:
            found.append((m.Qt, f"the chiefs at the {m.from_set} -> {m.to_set} change at "
                                f"Q_t = {m.Qt:.6g} (error estimate {m.error_estimate:.2g})"))
    return [text for _, text in sorted(found, key=lambda t: t[0])]


def unconverged(line) -> list[str]:
    """`unconverged_events` of a NeutralResult `line` (its crossings of every set, each once,
    and its mode changes)."""
    every = line.crossings + [c for cs in line.set_crossings.values() for c in cs]
    seen, unique = set(), []
    for c in every:                 # a dominant crossing is also its set's
        if (c.Qt, c.set) not in seen:
            seen.add((c.Qt, c.set))
            unique.append(c)
    return unconverged_events(line.scan, unique, line.mode_changes)


def check_converged(line, resolution, accuracy: str):
    """Raise UnconvergedChiefs (one line: how many, the first, the resolution to raise) if
    the result of the NeutralResult `line` rests on a chief that is not converged."""
    bad = unconverged(line)
    if bad:
        raise UnconvergedChiefs(
            f"{len(bad)} chief(s) deciding the result at M_t = {line.Mt:g} miss the "
            f"accuracy {accuracy} on P{resolution.degree} with {resolution.cells} cells, "
            f"first {bad[0]}: raise --cells (or --degree); no crossing or mode change is "
            "reported from unconverged eigenvalues")

