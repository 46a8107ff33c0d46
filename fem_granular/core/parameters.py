"""Material parameters (table 1 of the paper) and their validation."""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import numbers
from types import SimpleNamespace

import numpy as np

from fem_granular.core.errors import InputError, NoBaseStateError


def parameter(default: float, flag: str | None = None, help: str = "",
              range: tuple = (-math.inf, math.inf, True, True), continued: bool = True,
              forms: bool = True):
    """A Material field with everything the rest of the code derives from it (dataclasses
    field metadata): its CLI `flag` (None: no flag; it still reaches mpirun children, the
    cache keys and the forms), `help` text, `range` (lower, upper, lower open, upper open),
    whether a base-state continuation path varies it (`continued`; otherwise it is set
    in one jump, which is right only for fields the base state does not depend on), and
    whether the dimensionless forms of forms/ use it as p.<name> (`forms`: these, and only
    these, get exact sensitivities dOmega/dp and dQ_tc/dp; False for the dimensional scales
    d_p, rho_p, g, which only convert results to SI units afterwards)."""
    lo, hi, lo_open, hi_open = range
    return dataclasses.field(default=default, metadata={
        "flag": flag, "help": help, "range": (float(lo), float(hi), bool(lo_open), bool(hi_open)),
        "continued": bool(continued), "forms": bool(forms)})


INF = math.inf


@dataclasses.dataclass(frozen=True)
class Material:
    """Table 1 of the paper, plus v_m and g. Defaults are the paper's values.

    The single source of the parameters: to give the forms a new one, add one line here,
    `name: float = parameter(default, ...)` (a plain `name: float = default` works too:
    no CLI flag, unbounded, continued). Every solver passes it to the forms as a
    fem.Constant `p.<name>`; the CLI flags and their help (`cli_fields`), validation
    (`range`), the base-state continuation (`continued_fields`), the cache keys (`as_dict`),
    the forwarding to `mpirun` children (`to_json`/`from_json`) and the sensitivities
    (`form_fields`: `eig --sensitivity`, neutral's dQt, under each field's `json_name`) all
    follow the fields."""

    # Dimensional fields are bounded far beyond any granular experiment, so that every
    # product the post-processing forms (e.g. Q_0 = Q_t rho_p (d_p g)^(3/2)) stays finite.
    d_p: float = parameter(5e-4, "--dp", "particle diameter d_p in m", (0.0, 1.0, True, False),
                           continued=False, forms=False)
    rho_p: float = parameter(2500.0, "--rhop", "particle density rho_p in kg/m^3",
                             (0.0, 1e5, True, False), continued=False, forms=False)
    e_p: float = parameter(0.9, "--ep", "particle-particle restitution e_p",
                           (0.0, 1.0, True, False))
    e_w: float = parameter(0.5, "--ew", "particle-wall restitution e_w", (0.0, 1.0, False, False))
    phi: float = parameter(0.6, "--phi", "specularity coefficient phi'", (0.0, 1.0, False, False),
                           continued=False)
    alpha: float = parameter(1.6, "--alpha", "alpha of eq (4)", (0.0, 1e3, False, False),
                             continued=False)
    # cannot exceed FCC packing
    v_m: float = parameter(0.65, "--vm", "solids fraction at close packing v_m",
                           (0.0, 0.74048, True, False))
    g: float = parameter(9.81, "--g", "gravity g in m/s^2", (0.0, 1e4, True, False),
                         continued=False, forms=False)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            x = getattr(self, f.name)
            # numbers.Real admits numpy scalars; they are stored as float.
            if not isinstance(x, numbers.Real) or isinstance(x, (bool, np.bool_)) \
                    or not math.isfinite(x):
                raise InputError(f"{f.name} must be a finite number, got {x!r}")
            x = float(x)
            object.__setattr__(self, f.name, x)
            lo, hi, lo_open, hi_open = _meta(f)["range"]
            if (x < lo or (lo_open and x == lo)) or (x > hi or (hi_open and x == hi)):
                # repr: 1.0000001 must not print as 1 next to the interval (0, 1]
                raise InputError(f"{f.name} = {x!r} is outside {_interval(lo, hi, lo_open, hi_open)}")

    @property
    def eta(self) -> float:
        return (1 + self.e_p) / 2

    def replace(self, **changes) -> "Material":
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    # ---- what the rest of the code derives from the fields ----------------------------
    @classmethod
    def cli_fields(cls) -> list[tuple[str, str, str]]:
        """(flag, field, help with range and default) of every field that has a flag."""
        out = []
        for f in dataclasses.fields(cls):
            m = _meta(f)
            if m["flag"]:
                lo, hi, lo_open, hi_open = m["range"]
                where = ("" if (lo, hi) == (-INF, INF) else
                         f" {'>' if lo_open else '>='} {lo:g}" if hi == INF else
                         f" in {_interval(lo, hi, lo_open, hi_open)}")
                out.append((m["flag"], f.name, f"{m['help'] or f.name}{where} ({f.default:g})"))
        return out

    @classmethod
    def json_name(cls, name: str) -> str:
        """The name of field `name` in JSON records and sensitivity keys: its CLI flag without
        the dashes (--ep -> "ep", --vm -> "vm"), the field's own name if it has no flag."""
        flag = _meta(cls.__dataclass_fields__[name])["flag"]
        return flag.lstrip("-") if flag else name

    @classmethod
    def form_fields(cls) -> dict[str, str]:
        """{json name: field} of the fields the dimensionless forms use (`parameter(...,
        forms=True)`, the default), in declaration order: those with sensitivities."""
        out = {cls.json_name(f.name): f.name for f in dataclasses.fields(cls) if _meta(f)["forms"]}
        clash = set(out) & set(OPERATING_POINT)
        if clash or len(out) != len({f.name for f in dataclasses.fields(cls) if _meta(f)["forms"]}):
            raise ValueError(f"Material fields' JSON names clash: {sorted(clash) or out}")
        return out

    @classmethod
    def continued_fields(cls) -> tuple[str, ...]:
        """The fields a base-state continuation path varies (the others are set at once)."""
        return tuple(f.name for f in dataclasses.fields(cls) if _meta(f)["continued"])

    def to_json(self) -> str:
        """The whole material, its class included (a subclass with more fields survives),
        e.g. for `fem-granular ... --material-json` in an mpirun child."""
        cls = type(self)
        return json.dumps({"class": f"{cls.__module__}:{cls.__qualname__}",
                           "fields": self.as_dict()}, allow_nan=False)

    @staticmethod
    def from_json(text: str) -> "Material":
        try:
            d = json.loads(text)
            module, _, qualname = d["class"].partition(":")
            fields = dict(d["fields"])
        except (ValueError, TypeError, KeyError, AttributeError) as exc:
            raise InputError(f"bad material JSON ({exc})") from None
        try:
            obj = importlib.import_module(module)
            for part in qualname.split("."):
                obj = getattr(obj, part)
        except (ImportError, AttributeError) as exc:
            raise InputError(f"bad material JSON: no class {d['class']} ({exc})") from None
        if not (isinstance(obj, type) and issubclass(obj, Material)):
            raise InputError(f"bad material JSON: {d['class']} is not a Material")
        known = {f.name for f in dataclasses.fields(obj)}
        if set(fields) - known:
            raise InputError(f"bad material JSON: unknown fields {sorted(set(fields) - known)}")
        return obj(**fields)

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


_DEFAULT_META = {"flag": None, "help": "", "range": (-INF, INF, True, True), "continued": True,
                 "forms": True}
# Names the sensitivities give the wavenumber and the operating point, beside the fields'.
OPERATING_POINT = ("K", "Mt", "Qt")


def _meta(f: dataclasses.Field) -> dict:
    """A field's metadata; a field declared without `parameter` gets the defaults."""
    return {**_DEFAULT_META, **f.metadata}


# name, lower, upper, lower open, upper open (derived from the fields; kept for callers)
_RANGES = [(f.name, *_meta(f)["range"]) for f in dataclasses.fields(Material)]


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
# An emptying top (zero normal stress) ends the layer in a thin, dilute top layer that the
# default grading under-resolves (the record warns; README, validation): base states with
# such a top default to this grading instead (cli.resolution_from).
EMPTYING_TOP_GRADING = 5.0


def check_operating_point(Mt: float, Qt: float) -> None:
    """M_t > 0 and Q_t > 0, finite."""
    for name, x in (("M_t", Mt), ("Q_t", Qt)):
        # numbers.Real admits numpy scalars (np.int64(3), np.float32(19.8)) but not bool.
        if not isinstance(x, numbers.Real) or isinstance(x, (bool, np.bool_)) \
                or not math.isfinite(x):
            raise InputError(f"{name} must be a finite number, got {x!r}")
        if x <= 0:
            raise InputError(f"{name} must be positive, got {float(x)!r}")


def check_dissipative(material: Material) -> None:
    """A steady base state needs somewhere for the energy input to go."""
    if material.e_p == 1.0 and material.e_w == 1.0:
        raise NoBaseStateError("no steady base state exists with e_p = e_w = 1: nothing dissipates "
                         "the energy input (collisions with particles and plate are elastic)")
