"""The chief search at any operating point (`ChiefSearch`): the scan method (the reference)
here, the newton method in fem_granular.chiefs.newton; the definitions they share are in
fem_granular.chiefs.definitions."""

from __future__ import annotations

import dataclasses

import numpy as np

from fem_granular.chiefs.definitions import (TURN_DEPTH, Chief, Chiefs, KSearch, L_is_chief,
                                             brent_max, interior_maxima, maximum_brackets,
                                             resolve_turns)
from fem_granular.chiefs.newton import NewtonChiefs
from fem_granular.core import SolverError
from fem_granular.core import Material
from fem_granular.eigen import sensitivity


class ChiefSearch:
    """L and S chiefs at any operating point, for one material and resolution. The scan and
    the Brent iterations use the leading eigenvalue's fine-mesh variant
    (Spectrum.leading(variant="fine")); each chief found is then solved on both meshes for
    its error estimate. The spectrum's base solvers continue from the last point solved.
    With KSearch(method="newton") the same chiefs are located by Newton iteration from the
    neighbouring point (fem_granular.chiefs.newton), the scan only where that cannot be done.
    `solves` counts eigen solves (fine or coarse mesh); `factorisations` the LU
    factorisations of Newton's bordered systems."""

    def __init__(self, spectrum, search: KSearch = KSearch()):
        self.spectrum = spectrum
        self.search = search
        self.solves = 0
        self.scans = 0
        self.newton = None

    @property
    def factorisations(self) -> int:
        nw = self.newton
        return 0 if nw is None else nw.branch.factorisations + nw.coarse_branch.factorisations

    def at(self, Mt: float, Qt: float, material: Material | None = None,
           K_hint: float | None = None, local: bool = False, search_S: bool = True,
           neighbour: "Chiefs | None" = None) -> Chiefs:
        """Chiefs at (M_t, Q_t). With `local` and a K_hint, the S chief is followed from the
        hint by Brent iteration alone (no scan; for tracing one chief along a path, e.g. a
        neutral curve): the maximum found is the one continuing the hint's, not
        necessarily the largest. If Brent does not end inside its bracket, the full scan
        runs after all. `search_S=False` skips the S chief (returned as None, with a note)
        for callers that follow the L chief alone. `neighbour`: the Chiefs of the
        neighbouring point of a sweep (newton method: its S chief, or its absence, is
        followed; K_hint defaults to its K_S)."""
        if self.search.method == "newton":
            if neighbour is not None:
                K_hint = neighbour.S.K if neighbour.S is not None else None
            if self.newton is None and NewtonChiefs.available(self):
                self.newton = NewtonChiefs(self)
            if self.newton is not None:
                return self._at_newton(Mt, Qt, material, K_hint, search_S, neighbour)
        return self._at_scan(Mt, Qt, material, K_hint, local, search_S)

    def sensitivity(self, chiefs: Chiefs, which: str, params=("Qt",)) -> dict | None:
        """{p: dOmega/dp} of the `which` ("L" or "S") chief of `chiefs` (newton search:
        the eigenpair Newton converged to, at the current base state; the point is solved
        again if it is not the last one). At a chief dOmega_r/dK = 0, so dOmega_r/dp is
        also the total derivative of the chief's growth rate. None if it does not exist."""
        if self.search.method != "newton" or self.newton is None:
            raise SolverError("chief sensitivities need the newton chief search")
        nw = self.newton
        key = (float(chiefs.Mt), float(chiefs.Qt), self.spectrum.material)
        if getattr(nw, "points", {}).get("key") != key:
            self.at(chiefs.Mt, chiefs.Qt, neighbour=chiefs)
        point = nw.points.get(which)
        if point is None:
            return None
        return sensitivity(self.spectrum.fine, point.K, params, mode=nw.branch.mode(point))

    def _at_scan(self, Mt, Qt, material, K_hint, local, search_S) -> Chiefs:
        state = self.spectrum.set_point(Mt, Qt, material)
        cfg = self.search
        re, lead = self.fine_function()
        notes: list[str] = []
        L_chief = L_is_chief(re, cfg.delta)
        K_S = None
        if not search_S:
            notes.append("S chief not searched")
        elif local and K_hint is not None and K_hint > 0:
            K_S = brent_max(re, max(cfg.delta, K_hint - cfg.K_step), K_hint + cfg.K_step, cfg.xtol)
            if K_S is not None:
                notes.append("S chief followed locally from the previous K_S")
        if K_S is None and search_S:
            K_S = self._scan_max(re, L_chief, K_hint, notes)
        S = None if K_S is None else self._with_error("S", K_S, lead(K_S))
        K0 = self._with_error("L", 0.0, lead(0.0))
        return Chiefs(Mt=float(Mt), Qt=float(Qt), H_over_dp=state.H_over_dp, K0=K0,
                      L_is_chief=L_chief, S=S, notes=notes)

    def fine_function(self):
        """(re, lead): the fine leading eigenvalue as a memoised function of K."""
        cache: dict[float, complex] = {}

        def lead(K: float) -> complex:
            K = float(K)
            if K not in cache:
                cache[K] = self._fine_leading(K)
            return cache[K]

        return (lambda K: lead(K).real), lead

    def _at_newton(self, Mt, Qt, material, K_hint, search_S, neighbour) -> Chiefs:
        return self.newton.at(Mt, Qt, material, K_hint, search_S, neighbour)

    def scan_grid(self, re, notes):
        cfg = self.search
        grid = list(np.arange(0.0, cfg.K_max + 0.5 * cfg.K_step, cfg.K_step))
        values = [re(K) for K in grid]
        while values[-1] > values[-2] and grid[-1] + cfg.K_step <= cfg.K_limit + 1e-12:
            grid.append(grid[-1] + cfg.K_step)
            values.append(re(grid[-1]))
        if values[-1] > values[-2]:
            notes.append(f"Omega_r still rises at K = {grid[-1]:g}: the S chief may lie beyond")
        return grid, values

    def _scan_max(self, re, L_chief, K_hint, notes) -> float | None:
        """The K of the S chief (largest interior maximum), or None. The K_step grid is
        refined locally where its slopes may hide a turn (`resolve_turns`)."""
        cfg = self.search
        self.scans += 1
        grid, values = self.scan_grid(re, notes)
        coarse = maximum_brackets(grid, values, L_chief, cfg.delta)
        grid, values = resolve_turns(re, grid, values, cfg.K_step / 2**TURN_DEPTH)
        found = interior_maxima(re, grid, values, cfg.xtol, L_chief, cfg.delta,
                                hint=K_hint, hint_width=cfg.K_step)
        if not found:
            return None
        K_S = max(found, key=re)
        if not any(a < K_S < b for a, b in coarse):
            notes.append(f"S chief at K = {K_S:.6g} between the scan's grid points (grid "
                         "refined locally)")
        return K_S

    def curve(self, Mt: float, Qt: float, Ks, material: Material | None = None) -> dict:
        """The leading eigenvalue (fine-mesh variant) on the grid Ks, with its error estimate
        against half the cells: the Omega_r(K_x) curves of figs 10-11."""
        self.spectrum.set_point(Mt, Qt, material)
        re, im, err = [], [], []
        for K in Ks:
            e = self._with_error("S", float(K), self._fine_leading(float(K)))
            re.append(e.re)
            im.append(e.im)
            err.append(e.error_estimate)
        return {"K": np.asarray(Ks, dtype=float), "re": np.array(re), "im": np.array(im),
                "error_estimate": np.array(err)}

    # ---- eigenvalues -------------------------------------------------------------------------
    def _fine_leading(self, K: float) -> complex:
        cfg = self.search
        self.solves += 1
        return self.spectrum.leading(K, nev=cfg.nev, target=cfg.target, variant="fine").omega

    def _with_error(self, which: str, K: float, omega: complex) -> Chief:
        """The fine eigenvalue `omega` solved again on both meshes for its error estimate
        (an imaginary part below the estimate is set to 0 there)."""
        cfg = self.search
        target = max(cfg.target, omega.real + 1.0)
        vals = self.spectrum.eigenvalues(K, nev=cfg.nev, target=target)
        self.solves += 2
        best = min(vals, key=lambda e: abs(e.omega - omega))
        return Chief.of(which, K, best)


def search_for(search: KSearch, surface: str) -> KSearch:
    """The K search a surface can use: the Newton chief search (fem_granular.chiefs.newton)
    does not take the moving surface's bordered eigenproblem, so that one scans."""
    if surface != "flat" and search.method == "newton":
        return dataclasses.replace(search, method="scan")
    return search
