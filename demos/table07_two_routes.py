# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Beyond the paper: two routes to the moving-surface eigenvalues
#
# With the free surface moving, the eigenvalues at $K_x > 0$ come from the Fourier problem with
# the top conditions carried to the displaced surface to first order (`forms/surface.py`).
# The second route has neither a Fourier ansatz nor a boundary transfer: `ufl.derivative` of
# the nonlinear $(X, Y)$ residual (`forms/layer2d.py`, the surface moving with the map
# $Y = h(X, t)\,Y_0(s)$) at the base state, on a box periodic over one wavelength
# $L = 2\pi/K_x$ (dolfinx_mpc). Both use the same 1D mesh in $s$, so their difference, as the
# box is refined in $X$, falls at the $X$ discretisation's rate down to the difference of the
# two $s$ discretisations of one continuum problem. The table gives it at the four points of
# the issue that asked for it (A, B, and two unstable stationary points), complex pairs
# included, with the rates.
#
# Run: `.venv/bin/python demos/table07_two_routes.py [--out results/]` (a few minutes on 2
# cores; `--quick`: the two coarsest boxes). Part of `fem-granular reproduce`.

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.studies import run_scene
from fem_granular.studies import two_routes as study
from fem_granular.studies.verdicts import markdown, summary
# -

COLUMNS = ["point", "Mt", "Qt", "K", "cells", "Omega_re", "Omega_im", "fourier_error_estimate", "nx",
           "dofs", "box_re", "box_im", "difference"]


def rows(data):
    out = []
    for pt in data["points"]:
        for j, f in enumerate(pt["fourier"]):
            for row in pt["rows"]:
                z = row["eigenvalues"][j]
                out.append([pt["name"], pt["Mt"], pt["Qt"], pt["K"], pt["resolution"]["cells"],
                            f["omega"].real,
                            f["omega"].imag, f["error_estimate"], row["nx"], row["dofs"],
                            z.real, z.imag, row["differences"][j]])
    return out


def table(data) -> list[str]:
    nxs = data["nx"]
    lines = ["| point | cells in s | Omega (Fourier) | error estimate (s) | "
             + " | ".join(f"nx = {n}" for n in nxs) + " |",
             "|---|---|---|---|" + "---|" * len(nxs)]
    for pt in data["points"]:
        for j, f in enumerate(pt["fourier"]):
            w = f["omega"]
            cells = " | ".join(f"{row['differences'][j]:.2e}" for row in pt["rows"])
            lines.append(f"| {pt['name']} ({pt['Mt']:g}, {pt['Qt']:g}), K_x = {pt['K']:g} | "
                         f"{pt['resolution']['cells']} | {w.real:+.8f} {w.imag:+.8f}i | {f['error_estimate']:.1e} | {cells} |")
    return lines


def scene(out: Path, session=None, quick: bool = False) -> str:
    data = study.compute(quick=quick)
    files.write_csv(out / "table07_two_routes.csv", COLUMNS, rows(data))
    res = data["resolution"]
    verdicts = study.verdicts(data)
    return "\n".join([
        "## Beyond the paper: two routes to the moving-surface eigenvalues", "",
        f"|difference| between each Fourier eigenvalue (P{res['degree']} in s) and the nearest "
        "eigenvalue of the (X, Y) box's linearisation (the same s mesh; nx cells in X over one "
        "wavelength), per box:", "",
        *table(data), "",
        "Data: `table07_two_routes.csv`. " + summary(verdicts) + ":", "", markdown(verdicts),
        "", f"Study run time {data['runtime_s']:.1f} s."])


if __name__ == "__main__":
    run_scene(scene)
