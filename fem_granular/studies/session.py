"""A session shares compiled solvers and computed results across the scenes of one run.

`fem-granular reproduce` passes one Session to every demo, so a base state, a dispersion
relation or an eigenvector needed by two figures is computed once, and a solver compiled
for one resolution is reused by every figure at that resolution. Results are memoised by
every input that determines them (operating point, material, resolution, wavenumbers).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from forms.constitutive import DEFAULT_TOP

from fem_granular.base import BaseState, BaseStateSolver
from fem_granular.core import Material, Resolution


def resolution_of(cells=None, degree=None, grading=None) -> Resolution:
    """The Resolution of the scenes' keyword arguments, the defaults where absent."""
    r = Resolution()
    return Resolution(r.cells if cells is None else cells, r.degree if degree is None else degree,
                      r.grading if grading is None else grading)


def _key(*parts):
    out = []
    for p in parts:
        if isinstance(p, (Material, Resolution)):
            out.append(dataclasses.astuple(p))
        elif isinstance(p, (list, tuple, np.ndarray)):
            out.append(tuple(float(x) for x in np.ravel(p)))
        elif isinstance(p, (float, int, np.floating, np.integer)):
            out.append(float(p))
        else:
            out.append(p)
    return tuple(out)


class Session:
    def __init__(self):
        self._solvers: dict = {}
        self._spectra: dict = {}
        self._memo: dict = {}
        self.stats = {"base_solves": 0, "base_hits": 0, "eigen_solves": 0, "eigen_hits": 0}

    # ---- base states ---------------------------------------------------------------------
    def base_solver(self, cells=None, degree=None, grading=None,
                    material: Material = Material(), top: str = DEFAULT_TOP) -> BaseStateSolver:
        resolution = resolution_of(cells, degree, grading)
        key = (resolution, top)
        if key not in self._solvers:
            self._solvers[key] = BaseStateSolver(resolution, material, top=top)
        return self._solvers[key]

    def base(self, Mt, Qt, material: Material = Material(), cells=None, degree=None,
             grading=None, top: str = DEFAULT_TOP) -> BaseState:
        """The base state at (M_t, Q_t), solved once per session (continuing from the
        solver's previous solution); `top`: the top condition (forms.constitutive)."""
        key = _key("base", Mt, Qt, material, resolution_of(cells, degree, grading), top)
        if key in self._memo:
            self.stats["base_hits"] += 1
            return self._memo[key]
        state = self.base_solver(cells, degree, grading, material, top).solve(Mt, Qt, material)
        self.stats["base_solves"] += 1
        self._memo[key] = state
        return state

    def base_path(self, points, material: Material = Material(), **resolution):
        """Base states along a path [(M_t, Q_t), ...], in order, for continuation."""
        return [self.base(Mt, Qt, material, **resolution) for Mt, Qt in points]

    # ---- eigenproblems -------------------------------------------------------------------
    def spectrum(self, cells=None, degree=None, grading=None, three_d=False, surface="flat",
                 top=DEFAULT_TOP):
        """A Spectrum (fine + coarse eigenproblems) per resolution (and free surface: flat
        or moving), compiled once."""
        from fem_granular.eigen import Spectrum

        key = (resolution_of(cells, degree, grading), bool(three_d))
        if surface != "flat":          # flat keys as they were
            key = key + (surface,)
        if top != DEFAULT_TOP:         # refused by Spectrum (no stability problem); keyed
            key = key + (("top", top),)
        if key not in self._spectra:
            self._spectra[key] = Spectrum(key[0], three_d=key[1], surface=surface, top=top)
        return self._spectra[key]

    def _at_point(self, spectrum, Mt, Qt, material):
        if spectrum.point != (float(Mt), float(Qt), material):
            spectrum.set_point(Mt, Qt, material)

    def eigenvalues(self, Mt, Qt, K, Kz=0.0, material: Material = Material(), nev=6,
                    vectors=False, three_d=None, surface="flat", **resolution):
        """Eigenvalues (with error estimates) at one (M_t, Q_t, K, K_z) at the default target;
        with vectors=True each carries its normalised eigenvector (eigenvalue.mode.vector).
        three_d: the five-field problem (with W); default when K_z > 0 (at K_z = 0 it adds
        the pure W shear modes to the in-plane spectrum). `resolution`: cells, degree,
        grading (the defaults where absent)."""
        three_d = Kz > 0 if three_d is None else bool(three_d)
        key = _key("eig", Mt, Qt, K, Kz, material, nev, vectors, three_d,
                   resolution_of(**resolution), surface)
        if key in self._memo:
            self.stats["eigen_hits"] += 1
            return self._memo[key]
        s = self.spectrum(three_d=three_d, surface=surface, **resolution)
        self._at_point(s, Mt, Qt, material)
        vals = s.eigenvalues(K, Kz, nev=nev, vectors=vectors)
        self.stats["eigen_solves"] += 1
        self._memo[key] = vals
        return vals

    def leading(self, Mt, Qt, K, Kz=0.0, material: Material = Material(), nev=6,
                vectors=False, three_d=None, variant="resolved", surface="flat", **resolution):
        """The leading eigenvalue by the policy of fem_granular.eigen.spectrum (Spectrum.leading,
        `variant` one of its explicit variants), starting from the memoised eigenvalues."""
        three_d = Kz > 0 if three_d is None else bool(three_d)
        key = _key("lead", Mt, Qt, K, Kz, material, nev, vectors, three_d, variant,
                   resolution_of(**resolution), surface)
        if key in self._memo:
            self.stats["eigen_hits"] += 1
            return self._memo[key]
        vals = self.eigenvalues(Mt, Qt, K, Kz, material, nev, vectors, three_d, surface,
                                **resolution)
        s = self.spectrum(three_d=three_d, surface=surface, **resolution)
        self._at_point(s, Mt, Qt, material)
        lead = s.leading(K, Kz, nev=nev, vectors=vectors,
                         vals=None if variant == "fine" else vals, variant=variant)
        self._memo[key] = lead
        return lead

    def dispersion(self, Mt, Qt, Ks, material: Material = Material(), nev=6, surface="flat",
                   **resolution):
        """Dispersion relation (leading eigenvalue on the grid Ks, chiefs refined)."""
        from fem_granular.chiefs import dispersion

        key = _key("disp", Mt, Qt, Ks, material, nev, resolution_of(**resolution), surface)
        if key in self._memo:
            self.stats["eigen_hits"] += 1
            return self._memo[key]
        s = self.spectrum(surface=surface, **resolution)
        self._at_point(s, Mt, Qt, material)
        result = dispersion(s, Ks, nev=nev)
        self.stats["eigen_solves"] += 1
        self._memo[key] = result
        return result
