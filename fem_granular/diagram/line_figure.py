"""The diagram of a degenerate grid (one Q_t, one M_t, or one point), where figure 8's
contour map has no area to draw: Omega_r of both chiefs against the parameter that varies
(or at the one point), the neutral line Omega_r = 0, the rows' neutral points and mode
changes (one M_t), and below it K_x of the S chief."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.diagram.sweep import Diagram


def degenerate(diagram: Diagram) -> bool:
    """True if the grid has a single M_t or a single Q_t (no contour map can be drawn)."""
    return len(diagram.Mt) < 2 or len(diagram.Qt) < 2


def describe(diagram: Diagram) -> str:
    """What `plot_line` draws, for the command's note."""
    if len(diagram.Mt) == len(diagram.Qt) == 1:
        return (f"one grid point: fig08.png shows Omega_r of the chiefs at (M_t, Q_t) = "
                f"({diagram.Mt[0]:g}, {diagram.Qt[0]:g}) (a map needs two M_t and two Q_t)")
    if len(diagram.Qt) == 1:
        return (f"one Q_t: fig08.png is a line plot of Omega_r against M_t at Q_t = "
                f"{diagram.Qt[0]:g} (a map needs two M_t and two Q_t)")
    return (f"one M_t: fig08.png is a line plot of Omega_r against Q_t at M_t = "
            f"{diagram.Mt[0]:g} (a map needs two M_t and two Q_t)")


def plot_line(diagram: Diagram, path) -> Path:
    from fem_granular.core.plotting import close, figure

    along_Qt = len(diagram.Qt) > 1 or len(diagram.Mt) == 1
    x = np.asarray(diagram.Qt if along_Qt else diagram.Mt, float)
    fixed = (f"$M_t$ = {diagram.Mt[0]:g}" if along_Qt else f"$Q_t$ = {diagram.Qt[0]:g}")
    if len(diagram.Mt) == len(diagram.Qt) == 1:
        fixed = f"($M_t$, $Q_t$) = ({diagram.Mt[0]:g}, {diagram.Qt[0]:g})"

    def line(what):
        f = diagram.field(what)
        return np.ma.ravel(f[0, :] if along_Qt else f[:, 0])

    L, S, K0, K_S = line("L"), line("S"), line("K0"), line("K_S")
    style = "o-" if x.size > 1 else "o"
    fig, axes = figure(nrows=2, width=7.2, height=2.9, sharex=True)
    ax, kx = axes[0, 0], axes[1, 0]
    ax.axhline(0.0, color="k", lw=0.9, label=r"$\Omega_r = 0$ (neutral)")
    K0 = np.ma.masked_where(~np.ma.getmaskarray(L), K0)    # where it is the L chief: drawn as L
    if K0.count():
        ax.plot(x, K0, ":", color="0.6", marker=".",
                label=r"$\Omega_r$ at $K_x = 0$ (not a chief)")
    if L.count():
        ax.plot(x, L, style, color="0.35", lw=2.0, ms=5, label=r"$\Omega_r$ of L-C")
    if S.count():
        ax.plot(x, S, style, color="C0", lw=1.0, ms=4, label=r"$\Omega_r$ of S-C")
    row = diagram.rows[0] if along_Qt and len(diagram.Mt) == 1 and diagram.rows else None
    if row:      # the row's roots in Q_t (none without root finding)
        for k, c in enumerate(row["crossings"]):
            ax.plot([c["Qt"]], [0.0], "D", mfc="w", mec="k", ms=7, zorder=5,
                    label="neutral point (root)" if k == 0 else None)
        for k, m in enumerate(row["mode_changes"]):
            ax.axvline(m["Qt"], color="C3", ls="--", lw=1.0,
                       label="L/S mode change (root)" if k == 0 else None)
    ax.set_ylabel(r"$\Omega_r$")
    ax.margins(y=0.12)           # markers at the extremes stay clear of the frame
    where = "at one point" if x.size == 1 else "along one line"
    ax.set_title(f"Stability {where}, {fixed} (P{diagram.resolution.degree} on "
                 f"{diagram.resolution.cells} cells)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    if K_S.count():
        kx.plot(x, K_S, style, color="C0", lw=1.0, ms=4, label="$K_x$ of S-C")
        kx.margins(y=0.12)
        kx.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    else:
        kx.text(0.5, 0.5, "no S chief on this line", transform=kx.transAxes, ha="center",
                va="center", fontsize=9, color="0.3")
    kx.set_ylabel("$K_x$")
    kx.set_xlabel("$Q_t$" if along_Qt else "$M_t$")
    if x.size == 1:        # one point has no extent to set: centre it
        pad = max(abs(float(x[0])) * 0.05, 0.5)
        kx.set_xlim(float(x[0]) - pad, float(x[0]) + pad)
    files.save_figure(fig, path)
    close(fig)
    return Path(path)
