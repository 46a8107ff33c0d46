"""One line of constant M_t: its crossings of zero, each set's crossings and its mode changes
along Q_t (`neutral`, on fem_granular.chiefs.crossings.QtLine), as one `NeutralResult`."""

from __future__ import annotations

import dataclasses

import numpy as np

from fem_granular.chiefs.convergence import check_converged, unconverged
from fem_granular.chiefs.crossings import Crossing, ModeChange, QtLine
from fem_granular.chiefs.definitions import Chiefs
from fem_granular.chiefs.search import ChiefSearch
from fem_granular.core import InputError, Material


@dataclasses.dataclass
class NeutralResult:
    Mt: float
    scan: list[Chiefs]
    crossings: list[Crossing]
    set_crossings: dict[str, list[Crossing]]
    mode_changes: list[ModeChange]
    solves: int
    notes: list[str]

    def as_dict(self) -> dict:
        return {"Mt": self.Mt,
                "crossings": [c.as_dict() for c in self.crossings],
                "mode_changes": [m.as_dict() for m in self.mode_changes],
                "set_crossings": {k: [c.as_dict() for c in v] for k, v in self.set_crossings.items()},
                "scan": [{"Qt": c.Qt, "L": c.L.re if c.L else None,
                          "S": c.S.re if c.S else None, "K_S": c.S.K if c.S else None,
                          "dominant": c.dominant.set if c.dominant else None,
                          "verdict": c.dominant.verdict if c.dominant else None}
                         for c in self.scan],
                "eigen_solves": self.solves, "notes": self.notes,
                "unconverged": self.unconverged()}

    def unconverged(self) -> list[str]:
        """Where this line's result rests on an unconverged chief (`convergence.unconverged`)."""
        return unconverged(self)

    def check_converged(self, resolution, accuracy: str):
        """Raise UnconvergedChiefs if it does (`convergence.check_converged`)."""
        check_converged(self, resolution, accuracy)


def neutral(search: ChiefSearch, Mt: float, Qt_values, material: Material | None = None,
            xtol: float = 1e-4) -> NeutralResult:
    """Crossings of zero and mode changes along Q_t at fixed M_t, bracketed on Qt_values."""
    Qt_values = np.asarray(Qt_values, dtype=float)
    if Qt_values.size < 2 or np.any(np.diff(Qt_values) <= 0):
        raise InputError("the Q_t scan needs at least two increasing values")
    start = search.solves
    line = QtLine(search, Mt, material)
    scan = line.scan(Qt_values)
    crossings = line.crossings(Qt_values, "dominant", xtol)
    sets = {w: line.crossings(Qt_values, w, xtol) for w in ("L", "S")}
    changes = line.mode_changes(Qt_values, xtol)
    return NeutralResult(Mt=float(Mt), scan=scan, crossings=crossings, set_crossings=sets,
                         mode_changes=changes, solves=search.solves - start,
                         notes=line.notes)
