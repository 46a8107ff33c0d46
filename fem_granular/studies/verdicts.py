"""The report's claims as data: a `Verdict` is one statement of the paper (or one check of
ours), the paper's value, ours, and whether it holds, decided by a stated rule. Studies
compute verdicts from their data; `markdown` renders them, here and nowhere else, so that
every comparing sentence of the report is computed from the run that writes it.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

HOLDS = {True: "yes", False: "**no**", None: "n/a"}


@dataclasses.dataclass(frozen=True)
class Verdict:
    """claim: what is compared, one sentence; paper: the paper's value or statement (None:
    ours alone, e.g. a convergence check); ours: our computed value; holds: True, False, or
    None when the comparison is undecided (within the error estimate, say); rule: how `holds`
    was decided (tolerance, test), so a reader can check it; figure: where it is shown."""

    claim: str
    paper: object = None
    ours: object = None
    holds: bool | None = None
    rule: str = ""
    figure: str = ""

    def as_dict(self) -> dict:
        return {"claim": self.claim, "paper": _plain(self.paper), "ours": _plain(self.ours),
                "holds": self.holds, "rule": self.rule, "figure": self.figure}


def within(ours: float, paper: float, rel: float | None = None, abs_: float | None = None) -> bool:
    """|ours - paper| <= rel |paper| + abs_ (either tolerance may be left out)."""
    tol = (rel or 0.0) * abs(paper) + (abs_ or 0.0)
    return bool(abs(ours - paper) <= tol)


def compare(claim: str, ours: float, paper: float, rel: float | None = None,
            abs_: float | None = None, figure: str = "", digits: int = 4) -> Verdict:
    """A numerical claim: holds when `within` the stated tolerance; the rule says which."""
    parts = ([f"{rel:g} relative"] if rel else []) + ([f"{abs_:g} absolute"] if abs_ else [])
    return Verdict(claim=claim, paper=paper, ours=ours,
                   holds=within(ours, paper, rel, abs_) if parts else None,
                   rule=("within " + " + ".join(parts)) if parts else "no tolerance stated",
                   figure=figure)


def fmt(x, digits: int = 4) -> str:
    """A value as the report prints it: numbers to `digits` significant digits, complex as
    a +- bi, None as a dash, everything else as text. Never prints NaN."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, complex):
        if x.imag == 0:
            return fmt(x.real, digits)
        return f"{fmt(x.real, digits)} {'+' if x.imag >= 0 else '-'} {fmt(abs(x.imag), digits)}i"
    if isinstance(x, numbers.Real):
        x = float(x)
        if not math.isfinite(x):
            raise ValueError(f"refusing to print a non-finite value ({x!r})")
        return f"{x:.{digits}g}"
    return str(x)


def markdown(verdicts, digits: int = 4) -> str:
    """The verdicts as one Markdown table: claim | paper | ours | holds | rule."""
    rows = ["| claim | paper | ours | holds | rule |", "|---|---|---|---|---|"]
    for v in verdicts:
        cells = [v.claim, fmt(v.paper, digits), fmt(v.ours, digits), HOLDS[v.holds], v.rule]
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows)


def summary(verdicts) -> str:
    """'n of m claims hold' (undecided ones counted apart), computed from the verdicts."""
    decided = [v for v in verdicts if v.holds is not None]
    held = sum(1 for v in decided if v.holds)
    undecided = len(verdicts) - len(decided)
    text = f"{held} of {len(decided)} compared claims hold"
    return text + (f" ({undecided} undecided)" if undecided else "")


def _plain(x):
    if isinstance(x, complex):
        return {"re": x.real, "im": x.imag}
    return x


def shifted(ours: float, paper: float, spec: str = ".2f") -> str:
    """Our value as printed with its relative shift from the paper's: '26.50 (+1.0 %)'."""
    return f"{ours:{spec}} ({100 * (ours - paper) / paper:+.1f} %)"


def table(header, rows, digits: int = 4) -> str:
    """Data (not claims) as one Markdown table: `header` cells, then `rows` of cells; a
    string is printed as given (the caller formats a column that needs its own format),
    any other value through `fmt`. Pipes inside cells are escaped."""
    def cell(x):
        return (x if isinstance(x, str) else fmt(x, digits)).replace("|", "\\|")

    lines = ["| " + " | ".join(cell(h) for h in header) + " |",
             "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(x) for x in row) + " |" for row in rows]
    return "\n".join(lines)


def claims(intro: str, verdicts, digits: int = 4) -> list[str]:
    """A report section's lines for its verdicts: the intro, the table, how many hold."""
    return [intro, "", markdown(verdicts, digits), "", summary(verdicts) + "."]
