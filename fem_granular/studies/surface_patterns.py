"""Surface patterns at point B (paper section 6, eq (21), figures 22-24): the standing mode's
solids fraction at the free surface superposed in one, two or three horizontal directions
(stripes, squares, hexagons), and the symmetries those superpositions must have, checked on
the computed fields.
"""

from __future__ import annotations

import math
import time

import numpy as np

from fem_granular import patterns
from fem_granular.core import Resolution, paper
from fem_granular.studies.session import Session
from fem_granular.studies.verdicts import Verdict

FIGURE = {"stripes": 22, "squares": 23, "hexagons": 24}
# A symmetry holds when the operation changes the field by round-off only.
SYMMETRY_TOL = 1e-9
# What each superposition must be symmetric under (True) or not (False).
EXPECTED = {
    "stripes": {"shift along Z": True, "rotation by 90 deg": False},
    "squares": {"rotation by 90 deg": True, "rotation by 45 deg": False},
    "hexagons": {"rotation by 60 deg": True, "rotation by 120 deg": True,
                 "rotation by 30 deg": False},
}


def compute(Mt=paper.POINT_B[0], Qt=paper.POINT_B[1], K=paper.K_B,
            radius_wavelengths=patterns.DEFAULT_RADIUS_WAVELENGTHS, cells=None, degree=None,
            session=None) -> dict:
    """One eigenvector (by isotropy the mode is the same in every direction) and the three
    superpositions of eq (21) in a round container of `radius_wavelengths` wavelengths."""
    session = session or Session()
    t0 = time.perf_counter()
    e = patterns.leading_with_vector(session, Mt, Qt, K, cells=cells, degree=degree)
    radius = radius_wavelengths * 2 * math.pi / K
    surfaces = {name: patterns.surface_pattern(e.mode, K, name, radius=radius,
                                               error_estimate=e.error_estimate)
                for name in patterns.PATTERNS}
    return {"Mt": Mt, "Qt": Qt, "K": K, "eigenvalue": e, "surfaces": surfaces,
            "radius": radius, "cells": cells or Resolution().cells,
            "runtime_s": time.perf_counter() - t0}


def symmetries(surface) -> dict:
    """{operation: relative change of the field under it} (0 = symmetric), for the
    operations of EXPECTED[pattern], over the inner half of the container."""
    out = {}
    for what in EXPECTED[surface.pattern]:
        if what == "shift along Z":
            # Uniform along Z: shift by an arbitrary distance.
            X = np.linspace(-surface.radius / 2, surface.radius / 2, 401)
            p0 = _values(surface, X, 0.0)
            out[what] = float(np.max(np.abs(_values(surface, X, 1.2345) - p0))
                              / np.max(np.abs(p0)))
        else:
            angle = float(what.split()[2])
            out[what] = patterns.rotation_asymmetry(surface, angle)
    return out


def _values(surface, X, Z):
    return patterns.surface_field(surface.amplitude, surface.K, surface.pattern, X, Z)


def verdicts(data) -> list[Verdict]:
    """Each symmetry as the superposition requires; then the paper's alternating dense and
    dilute zones, which hold where every symmetry does."""
    out = []
    for name, surf in data["surfaces"].items():
        for what, value in symmetries(surf).items():
            want = EXPECTED[name][what]
            sym = value < SYMMETRY_TOL
            out.append(Verdict(f"{name} (figure {FIGURE[name]}): {what}",
                               "symmetric" if want else "not symmetric",
                               f"{value:.1e} ({'symmetric' if sym else 'not symmetric'})",
                               sym == want, f"symmetric when the change is below "
                               f"{SYMMETRY_TOL:g}", f"fig{FIGURE[name]}"))
    amp = data["surfaces"]["stripes"].amplitude
    spots = ("dense spots in a dilute network" if amp.real > 0 else
             "dilute spots in a dense network")
    out.append(Verdict("dark (dense) and bright (dilute) zones alternate at the surface: "
                       "stripes, a checkerboard of squares, a hexagonal lattice",
                       "alternating zones", f"hexagons: {spots} (v_e(1) "
                       f"{'> 0' if amp.real > 0 else '< 0'})",
                       all(v.holds for v in out), "every symmetry above as required",
                       "fig22-24"))
    return out
