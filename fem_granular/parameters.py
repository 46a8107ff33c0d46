"""Material parameters (table 1 of the paper) and their validation."""

from __future__ import annotations

import dataclasses
import math
import numbers
from types import SimpleNamespace

from .errors import InputError, NoBaseStateError


@dataclasses.dataclass(frozen=True)
class Material:
    """Table 1 of the paper, plus v_m and g. Defaults are the paper's values. To give the
    forms a new parameter, add a field here (with a range in _RANGES if it has one): every
    solver passes it to the forms as a fem.Constant `p.<name>`."""

    d_p: float = 5e-4       # particle diameter, m
    rho_p: float = 2500.0   # particle density, kg/m^3
    e_p: float = 0.9        # particle-particle restitution
    e_w: float = 0.5        # particle-wall restitution
    phi: float = 0.6        # specularity coefficient phi'
    alpha: float = 1.6      # alpha of eq (4)
    v_m: float = 0.65       # solids fraction at close packing
    g: float = 9.81         # gravity, m/s^2

    def __post_init__(self):
        for f in dataclasses.fields(self):
            x = getattr(self, f.name)
            if not isinstance(x, (int, float)) or isinstance(x, bool) or not math.isfinite(x):
                raise InputError(f"{f.name} must be a finite number, got {x!r}")
        for name, lo, hi, lo_open, hi_open in _RANGES:
            x = getattr(self, name)
            if (x < lo or (lo_open and x == lo)) or (x > hi or (hi_open and x == hi)):
                raise InputError(f"{name} = {x:g} is outside {_interval(lo, hi, lo_open, hi_open)}")

    @property
    def eta(self) -> float:
        return (1 + self.e_p) / 2

    def replace(self, **changes) -> "Material":
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def bundle(self, constant):
        """The parameters as the forms see them (`p.e_p`, `p.v_m`, ...): every field, each
        made by `constant(value)` (a fem.Constant in the solvers, the float itself in numpy
        post-processing). A field added to this class reaches every form this way."""
        return SimpleNamespace(**{f.name: constant(getattr(self, f.name))
                                  for f in dataclasses.fields(self)})

    def update(self, bundle):
        """Set the values of a bundle of fem.Constant made by `bundle`."""
        for f in dataclasses.fields(self):
            getattr(bundle, f.name).value = getattr(self, f.name)


# name, lower, upper, lower open, upper open
_RANGES = [
    ("d_p", 0.0, math.inf, True, True),
    ("rho_p", 0.0, math.inf, True, True),
    ("e_p", 0.0, 1.0, True, False),
    ("e_w", 0.0, 1.0, False, False),
    ("phi", 0.0, 1.0, False, False),
    ("alpha", 0.0, math.inf, False, True),
    ("v_m", 0.0, 0.74048, True, False),   # cannot exceed FCC packing
    ("g", 0.0, math.inf, True, True),
]


def _interval(lo, hi, lo_open, hi_open):
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


@dataclasses.dataclass(frozen=True)
class Resolution:
    """The 1D mesh and elements: `cells` Lagrange elements of `degree` on the mass coordinate
    s in [0, 1], nodes clustered at both ends by `grading` (0 = uniform; meshes.graded_nodes).
    Validated once, here; every solver takes one. The default serves single solves (base,
    eig, pattern); sweeps (neutral, diagram) use SWEEP_RESOLUTION, the coarsest mesh whose
    chief eigenvalues meet the sweeps' accuracy over the paper's range (benchmarks/
    bench_diagram.py measures it)."""

    cells: int = 48
    degree: int = 3
    grading: float = 3.0

    def __post_init__(self):
        for name, lo, hi in (("cells", 1, 20_000), ("degree", 1, 6)):
            x = getattr(self, name)
            if isinstance(x, bool) or not isinstance(x, numbers.Integral) or not lo <= x <= hi:
                raise InputError(f"{name} must be an integer from {lo} to {hi}, got {x!r}")
            object.__setattr__(self, name, int(x))
        g = self.grading
        if isinstance(g, bool) or not isinstance(g, numbers.Real) or not math.isfinite(g) \
                or not 0.0 <= g <= 20.0:
            raise InputError(f"grading must be a number in [0, 20], got {g!r}")
        object.__setattr__(self, "grading", float(g))

    def with_cells(self, cells: int) -> "Resolution":
        return dataclasses.replace(self, cells=cells)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


SWEEP_RESOLUTION = Resolution(cells=16, degree=4, grading=3.0)


def check_operating_point(Mt: float, Qt: float) -> None:
    """M_t > 0 and Q_t > 0, finite."""
    for name, x in (("M_t", Mt), ("Q_t", Qt)):
        if not isinstance(x, (int, float)) or isinstance(x, bool) or not math.isfinite(x):
            raise InputError(f"{name} must be a finite number, got {x!r}")
        if x <= 0:
            raise InputError(f"{name} must be positive, got {x:g}")


def check_dissipative(material: Material) -> None:
    """A steady base state needs somewhere for the energy input to go."""
    if material.e_p == 1.0 and material.e_w == 1.0:
        raise NoBaseStateError("no steady base state exists with e_p = e_w = 1: nothing dissipates "
                         "the energy input (collisions with particles and plate are elastic)")
