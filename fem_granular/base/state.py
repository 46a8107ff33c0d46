"""A solved base state: profiles in the height Y, balances, its own checks, the JSON record.

The solver (fem_granular.base.solver) works in the mass coordinate s on the unknowns
a = logit(v / v_m) and theta = log T*; this module maps them back to v(Y), T*(Y) through
the mass-coordinate map (fem_granular.base.profile) and evaluates the balances with the same
constitutive functions the forms use (forms.constitutive works on numpy too).

Zero normal stress at the top (`top="zero-stress"`, Richman & Martin 1992) empties the
surface: v(1) = 0 and the layer is an atmosphere without a top, v ~ exp(-y / T*(1)) far up,
so the true height is infinite (M_t \\int ds / v diverges). For such a state `H_over_dp` (and
H, C = d_p / H, Y = y / H) means the height below which all but the fraction
MASS_ABOVE_H of the holdup lies; the record says so ("height": definition, the fraction,
the scale height T*(1) of the exponential tail, "infinite": true), and the mass check in Y
expects M_t (1 - MASS_ABOVE_H) below it. Profiles at any height in particle diameters:
`profiles_y`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import ufl
from dolfinx import fem

from forms import basestate as base_forms
from forms import constitutive as law

from fem_granular.core import SolverError
from fem_granular.core import Material, Resolution
from fem_granular.base.profile import AtmosphereMap, IntervalEvaluator, MassCoordinateMap, legendre_gauss

# Every returned state closes its energy balance and mass constraint to these (relative)
# tolerances: far above what converged states show even on coarse meshes (README,
# "reliability"), far below what a non-solution gives.
IMBALANCE_TOL = 1e-4
# A returned state whose energy balance closes only to more than this (relative) carries a
# warning: converged states on the default and sweep meshes close it to round-off (~1e-15),
# on 8 cells of degree 2 to ~1e-7 (the post-processing quadrature against the form's); more
# means a very coarse mesh, or a term of the residual outside the balance's functions.
BALANCE_WARN = 1e-6
MASS_TOL = 1e-6
# Below this solids fraction a failure message points at the dilute top of the bed.
DILUTE_WARN = 1e-6
# An empty surface (zero normal stress): H/d_p is the height with this fraction of the
# holdup above it (all but 0.01 %).
MASS_ABOVE_H = 1e-4


def solids_fraction(a, v_m, s=None):
    """v = v_m / (1 + exp(-a)) (UFL or numpy). With the mass coordinate s (an emptying top,
    fem_granular.base.solver): the shifted logit, v = v_m (1 - s) / ((1 - s) + exp(-a)),
    which is 0 at s = 1 exactly."""
    exp = ufl.exp if isinstance(a, ufl.core.expr.Expr) else np.exp
    if s is None:
        return v_m / (1 + exp(-a))
    return v_m * (1 - s) / ((1 - s) + exp(-a))


def temperature(theta):
    exp = ufl.exp if isinstance(theta, ufl.core.expr.Expr) else np.exp
    return exp(theta)


@dataclasses.dataclass
class BaseState:
    """A converged base state with its post-processing. Profiles are functions of Y."""

    Mt: float
    Qt: float
    material: Material
    resolution: Resolution
    function: fem.Function           # (a, theta) on the mass-coordinate mesh
    evaluator: IntervalEvaluator
    newton_iterations: int
    continuation_steps: int
    runtime_s: float
    newton_range: dict | None = None  # extremes of v and T* over every Newton iterate
    top: str = law.DEFAULT_TOP        # the top condition (forms.constitutive.TOP_CONDITIONS)

    def __post_init__(self):
        if self.empty_surface:
            self.map = AtmosphereMap(self.evaluator, self.psi, self.Mt, MASS_ABOVE_H)
        else:
            self.map = MassCoordinateMap(self.evaluator, self.v_of_s, self.Mt)

    @property
    def empty_surface(self) -> bool:
        """True for a top condition that forces v(1) = 0 (zero normal stress)."""
        return self.top in law.EMPTYING_TOPS

    @property
    def cells(self) -> int:
        return self.resolution.cells

    @property
    def degree(self) -> int:
        return self.resolution.degree

    @property
    def grading(self) -> float:
        return self.resolution.grading

    # ---- fields in the mass coordinate -------------------------------------------------
    def _at(self, s):
        return self.evaluator.eval(self.function, s)

    def v_of_s(self, s):
        s = np.asarray(s, dtype=np.float64).ravel()
        return solids_fraction(self._at(s)[:, 0], self.material.v_m,
                               s if self.empty_surface else None)

    def psi(self, s, q):
        """v / (1 - s) of an empty-surface state at s, with q = 1 - s given separately (it is
        below the spacing of doubles near 1 high in the atmosphere): finite and positive up to
        the surface."""
        ea = np.exp(self._at(s)[:, 0])
        return self.material.v_m * ea / (1 + np.asarray(q, dtype=np.float64).ravel() * ea)

    def _profiles_sigma(self, sigma):
        """v and T* of an empty-surface state at sigma = -ln(1 - s)."""
        s, q = -np.expm1(-sigma), np.exp(-sigma)
        vals = self._at(s)
        return self.psi(s, q) * q, temperature(vals[:, 1])

    def T_of_s(self, s):
        return temperature(self._at(s)[:, 1])

    # ---- geometry ------------------------------------------------------------------------
    @property
    def H_over_dp(self) -> float:
        return float(self.map.h)

    @property
    def H(self) -> float:
        return self.H_over_dp * self.material.d_p

    @property
    def C(self) -> float:
        return 1.0 / self.H_over_dp

    def node_Y(self) -> np.ndarray:
        if self.empty_surface:  # the nodes below the height h, and h itself
            return self.map.y_of_sigma(self.map.sigma_nodes) / self.map.h
        return self.map.y_nodes / self.map.h

    def profiles_y(self, y) -> tuple[np.ndarray, np.ndarray]:
        """Solids fraction and T* at heights y in particle diameters (for an empty surface at
        any y >= 0; otherwise 0 <= y <= H/d_p)."""
        y = np.asarray(y, dtype=np.float64).ravel()
        if self.empty_surface:
            return self._profiles_sigma(self.map.sigma_of_y(y))
        return self.profiles(y / self.map.h)

    # ---- profiles in Y ---------------------------------------------------------------------
    def profiles(self, Y) -> tuple[np.ndarray, np.ndarray]:
        """Solids fraction and T* at heights Y in [0, 1]."""
        if self.empty_surface:
            Y = np.clip(np.asarray(Y, dtype=np.float64).ravel(), 0.0, 1.0)
            return self._profiles_sigma(self.map.sigma_of_y(Y * self.map.h))
        s = self.map.s_of_Y(Y)
        vals = self._at(s)
        return solids_fraction(vals[:, 0], self.material.v_m), temperature(vals[:, 1])

    def v_max(self) -> tuple[float, float]:
        """(Y_c, v_max): height and value of the densest point (the line of v maxima, fig 3)."""
        from scipy.optimize import minimize_scalar

        s = np.linspace(0.0, 1.0, 8 * self.cells * self.degree + 1)
        v = self.v_of_s(s)
        k = int(np.argmax(v))
        if k in (0, len(s) - 1):
            s_star = s[k]
        else:
            res = minimize_scalar(lambda x: -self.v_of_s(np.array([x]))[0],
                                  bounds=(s[k - 1], s[k + 1]), method="bounded",
                                  options={"xatol": 1e-12})
            s_star = res.x
        return float(self.map.Y(np.array([s_star]))[0]), float(self.v_of_s(np.array([s_star]))[0])

    # ---- balances ------------------------------------------------------------------------------
    def _params(self):
        m = self.material
        return m.bundle(float)

    def energy_balance(self) -> dict:
        """Plate input = wall loss + collisional dissipation (units of Q_t), by Gauss
        quadrature of the discrete solution independent of the form's own quadrature, from
        the functions the residual is built of (forms.basestate): the plate's term is
        constitutive.plate_energy_flux as a whole (into_bed = its negative, the upward flux
        just above the plate), split into its part plate_energy_input and all the rest the
        plate takes back, plate_energy_loss ("wall_loss": the paper's wall loss, plus any
        term added to the plate condition); the bulk sink is dissipation_density. No term is
        listed here by hand, so an edit of forms/ appears in the balance by itself; a term
        the residual has outside these functions shows as an imbalance (`validate`)."""
        p = self._params()
        s0 = np.array([0.0])
        v0, T0 = self.v_of_s(s0)[0], self.T_of_s(s0)[0]
        supply = float(law.plate_energy_input(v0, T0, self.Qt, p))
        into_bed = -float(law.plate_energy_flux(v0, T0, self.Qt, p))
        loss = float(law.plate_energy_loss(v0, T0, self.Qt, p))
        pts, wts = self.evaluator.gauss()
        v, T = self.v_of_s(pts.ravel()), self.T_of_s(pts.ravel())
        diss = float(np.sum(wts.ravel() * base_forms.dissipation_density(v, T, self.Mt, p)))
        return {"input_flux": supply, "wall_loss": loss, "into_bed": into_bed,
                "dissipation": diss, "relative_imbalance": (into_bed - diss) / supply}

    def upward_flux(self, Y) -> np.ndarray:
        """Upward flux of pseudo-thermal energy at heights Y (units of Q_t), from the
        integrated balance: the flux into the bed at the plate (input minus wall loss,
        forms.constitutive.plate_energy_flux), minus dissipation below Y. At Y = 0 this is
        the flux just above the plate; the input itself is Q_t."""
        p = self._params()
        s_targets = self.map.s_of_Y(Y)
        bal = self.energy_balance()
        xi, wt = legendre_gauss(16)
        out = np.empty_like(s_targets)
        ev = self.evaluator
        # cumulative dissipation per cell, then a partial cell
        pts, wts = ev.gauss()
        v, T = self.v_of_s(pts.ravel()), self.T_of_s(pts.ravel())
        dens = base_forms.dissipation_density(v, T, self.Mt, p).reshape(pts.shape)
        cum = np.concatenate([[0.0], np.cumsum(np.sum(wts * dens, axis=1))])
        for i, s in enumerate(s_targets):
            k = int(ev.locate(np.array([s]))[0])
            a = ev.left[k]
            q = a + 0.5 * (s - a) * (xi + 1)
            vq, Tq = self.v_of_s(q), self.T_of_s(q)
            part = 0.5 * (s - a) * np.sum(wt * base_forms.dissipation_density(vq, Tq, self.Mt, p))
            out[i] = bal["into_bed"] - (cum[k] + part)
        return out

    def mass_residual(self) -> float:
        """|M_t - (H/d_p) int_0^1 v dY| / M_t with the integral taken in Y (eq 18): Gauss
        points in Y on the image of every cell, mapped back through s(Y). In the mass
        coordinate the constraint holds by construction; this checks the map Y <-> s and
        the evaluation of profiles in Y that every output goes through."""
        Yn = self.node_Y()
        # v(Y) can change by orders of magnitude inside one cell of a dilute bed.
        xi, wt = legendre_gauss(40)
        a, b = Yn[:-1, None], Yn[1:, None]
        Yq = 0.5 * (a + b) + 0.5 * (b - a) * xi[None, :]
        v, _ = self.profiles(Yq.ravel())
        integral = float(np.sum(0.5 * (b - a) * wt[None, :] * v.reshape(Yq.shape)))
        # Below the height h of an empty-surface state lies all but MASS_ABOVE_H of the mass.
        below = self.Mt * (1.0 - MASS_ABOVE_H) if self.empty_surface else self.Mt
        return abs(below - self.H_over_dp * integral) / self.Mt

    def validate(self):
        """A converged Newton iteration is not yet a solution: the state must close its own
        energy balance, evaluated independently of the weak form (post-processing quadrature;
        cheap, so every solve checks it; the mass constraint in Y is checked where profiles
        in Y are reported, as_dict).
        The global energy balance holds to round-off for the discrete solution up to the
        quadrature error of coarse meshes; an iterate stuck where the equations degenerate
        (e.g. M_t so small that every term is below round-off) fails it by O(1)."""
        H = self.H_over_dp
        if not (math.isfinite(H) and H > 0):
            raise SolverError(f"the base state at (M_t, Q_t) = ({self.Mt:g}, {self.Qt:g}) has no "
                              f"finite bed height (H/d_p = {H!r}): not a solution")
        bal = self.energy_balance()
        imbalance = bal["relative_imbalance"]
        if not (math.isfinite(imbalance) and abs(imbalance) <= IMBALANCE_TOL):
            raise SolverError(
                f"the base state at (M_t, Q_t) = ({self.Mt:g}, {self.Qt:g}) fails its own energy "
                f"balance: input {bal['input_flux']:.6g}, wall loss {bal['wall_loss']:.6g}, "
                f"dissipation {bal['dissipation']:.6g} (relative imbalance {imbalance:.1e} > "
                f"{IMBALANCE_TOL:.0e}); Newton stopped on an iterate that is not a solution "
                "(parameters far outside the model's range, or a mesh too coarse: raise --cells)")

    def _checked_mass_residual(self) -> float:
        """The mass constraint in Y (a check of the s <-> Y map every profile in Y goes
        through): a record whose profiles fail it is an error, not an answer."""
        mass = self.mass_residual()
        if not (math.isfinite(mass) and mass <= MASS_TOL):
            raise SolverError(
                f"the base state at (M_t, Q_t) = ({self.Mt:g}, {self.Qt:g}) fails the mass "
                f"constraint in Y (relative residual {mass:.1e} > {MASS_TOL:.0e}): the bed is so "
                f"dilute (H/d_p = {self.H_over_dp:.3g}) that its profiles in Y are not resolved "
                "by this mesh (raise --cells or --grading)")
        return mass

    def warnings(self) -> list[str]:
        """Where the state, although converged, lies outside the model's comfortable range."""
        out = []
        bal = self.energy_balance()
        if abs(bal["relative_imbalance"]) > BALANCE_WARN:
            out.append(f"the energy balance closes only to {bal['relative_imbalance']:.1e} of the "
                       f"input (more than {BALANCE_WARN:g}; refused past {IMBALANCE_TOL:g}): a "
                       "coarse mesh (raise --cells), or a term of the residual in forms/ "
                       "outside plate_energy_flux and dissipation_density")
        v_top = float(self.v_of_s(np.array([1.0]))[0])
        if v_top < DILUTE_WARN and not self.empty_surface:
            out.append(f"extremely dilute top: v = {v_top:.1e} at the free surface and H/d_p = "
                       f"{self.H_over_dp:.3g}; the continuum closures lose meaning there and the "
                       "thin atmosphere needs a check of the error estimate")
        return out

    def as_dict(self, at=None) -> dict:
        """The JSON record of `fem-granular base --json`."""
        Y = self.node_Y() if at is None else np.asarray(at, dtype=float)
        v, T = self.profiles(Y)
        Yc, vmax = self.v_max()
        m = self.material
        out = {
            "Mt": self.Mt, "Qt": self.Qt,
            "parameters": m.as_dict(),
            "H_over_dp": self.H_over_dp,
            "H": self.H,
            "C": self.C,
            "m_p_kg_per_m2": self.Mt * m.rho_p * m.d_p,
            "Q0_W_per_m2": self.Qt * m.rho_p * (m.d_p * m.g) ** 1.5,
            "Y": Y.tolist(), "v": v.tolist(), "T": T.tolist(),
            "v_max": {"Y": Yc, "v": vmax},
            "top_pressure": float(law.top_pressure(v[-1] if Y[-1] == 1.0 else self.profiles([1.0])[0][0],
                                                  self._params(), self.top)),
            "top": self.top,
            "mass_residual": self._checked_mass_residual(),
            "warnings": self.warnings(),
            "energy_balance": self.energy_balance(),
            "solver": {"cells": self.cells, "degree": self.degree, "grading": self.grading,
                       "newton_iterations": self.newton_iterations,
                       "continuation_steps": self.continuation_steps,
                       "newton_range": self.newton_range,
                       "runtime_s": self.runtime_s},
        }
        if self.empty_surface:
            out["height"] = self.height_record()
        _assert_finite(out)
        return out

    def height_record(self) -> dict:
        """What H/d_p means for a state with an empty surface (its true height is infinite)."""
        T_top = float(self.T_of_s(np.array([1.0]))[0])
        return {"infinite": True, "mass_fraction_above_H": MASS_ABOVE_H,
                "H_over_dp": self.H_over_dp, "scale_height_over_dp": T_top,
                "definition": ("zero normal stress empties the surface (v = 0 there): the layer "
                               "is an atmosphere whose solids fraction decays like exp(-y / T*(1)) "
                               "(y in particle diameters; scale height T*(1) = "
                               "scale_height_over_dp), so its height is infinite; H_over_dp, H, C "
                               "and Y = y / H refer to the height below which all but the fraction "
                               "mass_fraction_above_H of the holdup lies")}


def _assert_finite(obj, path="result"):
    """No NaN or infinity ever leaves as a result."""
    if isinstance(obj, dict):
        for k, x in obj.items():
            _assert_finite(x, f"{path}.{k}")
    elif isinstance(obj, (list, tuple)):
        for i, x in enumerate(obj):
            _assert_finite(x, f"{path}[{i}]")
    elif isinstance(obj, float) and not math.isfinite(obj):
        raise SolverError(f"non-finite value in {path}: the solution is not trustworthy")


def error_estimate(fine: BaseState, coarse: BaseState, heights: int = 201) -> dict:
    """Self-convergence estimate of `fine` from a solve on fewer cells (same degree): the
    drift between them divided by 2^r - 1 per halving, r the observed order (2p for H, an
    integral of the solution; p + 1 for the profiles in the max norm; tests check both)."""
    if fine.degree != coarse.degree:
        raise ValueError("error_estimate compares two resolutions of the same degree")
    if fine.empty_surface:
        return _empty_surface_estimate(fine, coarse, heights)
    halvings = math.log2(fine.cells / coarse.cells)
    p = fine.degree
    Y = np.linspace(0.0, 1.0, heights)
    vf, Tf = fine.profiles(Y)
    vc, Tc = coarse.profiles(Y)
    drift_H = abs(fine.H_over_dp - coarse.H_over_dp) / fine.H_over_dp
    drift_v = float(np.max(np.abs(vf - vc) / vf))
    drift_T = float(np.max(np.abs(Tf - Tc) / Tf))
    profile_factor = 2.0 ** ((p + 1) * halvings) - 1.0
    return {"H_rel": drift_H / (2.0 ** (2 * p * halvings) - 1.0),
            "v_rel": drift_v / profile_factor, "T_rel": drift_T / profile_factor,
            "coarse_cells": coarse.cells,
            "method": "relative drift against coarse_cells / (2^(rate * halvings) - 1), "
                      "rate 2p for H and p+1 for the profiles"}


def _empty_surface_estimate(fine: BaseState, coarse: BaseState, heights: int) -> dict:
    """The estimate for an empty surface (zero normal stress): the drift itself, compared at
    the same heights y in particle diameters (0 to the fine state's H/d_p), with no rate
    assumed. g0's (v/v_m)^(1/3) puts a (1 - s)^(4/3) term into v / (1 - s) at the empty
    surface, so the observed order depends on how well the mesh resolves the thin top layer
    (p + 1 for the profiles and 2p for H only once it does, e.g. with --grading 5); the drift
    bounds the fine error whenever the error at least halves as the cells double (order >= 1;
    an under-resolved top layer can converge more slowly: `estimate_warnings` says so where
    the drift is large; a slow or non-monotone convergence with a small drift, which two
    solves cannot tell apart from a fast one, goes unwarned)."""
    y = np.linspace(0.0, fine.H_over_dp, heights)
    vf, Tf = fine.profiles_y(y)
    vc, Tc = coarse.profiles_y(y)
    return {"H_rel": abs(fine.H_over_dp - coarse.H_over_dp) / fine.H_over_dp,
            "v_rel": float(np.max(np.abs(vf - vc) / vf)),
            "T_rel": float(np.max(np.abs(Tf - Tc) / Tf)),
            "coarse_cells": coarse.cells,
            "method": "relative drift against coarse_cells at the same heights y (particle "
                      "diameters), not divided by any rate (empty surface: the order depends "
                      "on the resolution of the top layer)"}


# An empty surface's profiles whose estimate exceeds this are flagged (estimate_warnings).
RESOLUTION_WARN = 1e-3


def estimate_warnings(state: BaseState, estimate: dict | None) -> list[str]:
    """Warnings for a record's error estimate: an empty surface whose thin top layer (width
    ~ v T*(1) / M_t in s) the mesh does not resolve converges slowly, and then the drift
    is the error's size rather than a bound."""
    if estimate is None or not state.empty_surface:
        return []
    worst = max(estimate["v_rel"], estimate["T_rel"])
    if worst <= RESOLUTION_WARN:
        return []
    return [f"the empty surface's thin top layer is under-resolved (profile drift {worst:.1e} "
            f"against {estimate['coarse_cells']} cells, above {RESOLUTION_WARN:g}; the error may be "
            f"as large as the drift or larger): raise --grading (5 resolves it at the figure-7 points) or "
            "--cells"]
