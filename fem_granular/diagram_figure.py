"""The diagram's outputs: DIR/diagram.csv, DIR/diagram.json and DIR/fig08.png, replaced
together (all three are written to temporary names in DIR first, then renamed: a failure
at any stage leaves the previous set untouched, never a new CSV beside an old JSON), and the
figure itself (paper fig 8)."""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np

from . import io
from .errors import InputError
from .sweep import Diagram

POINT_A = (3.0, 19.83)
POINT_B = (4.75, 51.31)
OUTPUT_NAMES = ("diagram.csv", "diagram.json", "fig08.png")


def check_writable(directory, what="--out"):
    """Check (io.check_output) and create `directory` before any computation, so an
    unwritable output fails at once (InputError)."""
    directory = io.check_output(directory, what=what, directory=True)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{what} {directory} is not writable ({exc.strerror or exc})") from None


def write_outputs(diagram: Diagram, out) -> list[Path]:
    """diagram.csv, diagram.json and fig08.png in `out`, replaced together."""
    out = Path(out)
    paths = [out / name for name in OUTPUT_NAMES]
    # Everything that can fail (a non-finite number, the plot) happens before any rename.
    text = json.dumps(diagram.as_dict(), indent=1, allow_nan=False) + "\n"
    with contextlib.ExitStack() as stack:
        # io.atomic_path renames each temporary file when the stack unwinds, after the
        # body has written all three; an exception removes them all instead.
        tmps = [stack.enter_context(io.atomic_path(p)) for p in paths]
        io.write_csv(tmps[0], Diagram.CSV_HEADER, diagram.csv_rows())
        tmps[1].write_text(text)
        plot_fig08(diagram, tmps[2])
    return paths


def root_lines(diagram: Diagram):
    """(neutral points [(M_t, Q_t, set)], dividing points [(M_t, Q_t, from, to)]) from the
    rows' root finding."""
    neutral, dividing = [], []
    for row in diagram.rows:
        if not row:
            continue
        neutral += [(row["Mt"], c["Qt"], c["set"]) for c in row["crossings"]]
        dividing += [(row["Mt"], m["Qt"], m["from"], m["to"]) for m in row["mode_changes"]]
    return neutral, dividing


def _branch_segments(points, diagram: Diagram):
    """Join switch points of the same kind (L -> S or S -> L) on neighbouring M_t rows
    whose Q_t are close (a quarter of the Q_t range): the branches of the dividing line."""
    rows = {float(m): i for i, m in enumerate(diagram.Mt)}
    span = float(diagram.Qt[-1] - diagram.Qt[0])
    segs = []
    for a in points:
        for b in points:
            if (a[2], a[3]) != (b[2], b[3]) or rows[b[0]] != rows[a[0]] + 1:
                continue
            if abs(b[1] - a[1]) < 0.25 * span:
                segs.append((a, b))
    return segs


def plot_fig08(diagram: Diagram, path, title=None, extra=None):
    """Contours of Omega_r of the L chief (thick) and the S chief (thin) where each exists,
    the neutral contour of the dominant, the L/S dividing line (grid contour of
    Omega_L - Omega_S), root-found neutral and dividing points, and points A and B."""
    from .plotting import close, figure

    fig, axes = figure(width=7.5, height=6.0)
    ax = axes[0, 0]
    X, Y = np.meshgrid(diagram.Mt, diagram.Qt, indexing="ij")
    L, S, dom = diagram.field("L"), diagram.field("S"), diagram.field("dominant")
    levels = [-0.4, -0.2, -0.1, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4]
    if L.count() > 3:
        cl = ax.contour(X, Y, L, levels=levels, colors="0.45", linewidths=2.0,
                        linestyles="solid")
        ax.clabel(cl, fontsize=7, fmt="%g")
    if S.count() > 3:
        cs = ax.contour(X, Y, S, levels=levels, colors="C0", linewidths=0.8,
                        linestyles="solid")
        ax.clabel(cs, fontsize=7, fmt="%g")
    if dom.count() > 3:
        ax.contour(X, Y, dom, levels=[0.0], colors="k", linewidths=2.2)
    gap = L - S
    if gap.count() > 3:
        ax.contour(X, Y, gap, levels=[0.0], colors="C3", linewidths=1.0, linestyles="--")
    neutral, dividing = root_lines(diagram)
    if neutral:
        ax.plot([p[0] for p in neutral], [p[1] for p in neutral], "ko", ms=4, mfc="w",
                label=r"$\Omega_r = 0$ (root finding)")
    if dividing:
        ax.plot([p[0] for p in dividing], [p[1] for p in dividing], "s", color="C3", ms=4,
                mfc="w", label="L/S switch (root finding)")
        for a, b in _branch_segments(dividing, diagram):
            ax.plot([a[0], b[0]], [a[1], b[1]], color="C3", lw=1.0)
    for name, (m, q) in (("A", POINT_A), ("B", POINT_B)):
        ax.plot([m], [q], "k*", ms=10)
        ax.annotate(name, (m, q), textcoords="offset points", xytext=(5, 5), fontsize=11)
    if extra is not None:
        extra(ax)
    ax.plot([], [], color="0.45", lw=2.0, label=r"$\Omega_r$ of L-C")
    ax.plot([], [], color="C0", lw=0.8, label=r"$\Omega_r$ of S-C")
    ax.plot([], [], color="k", lw=2.2, label="neutral (dominant, grid)")
    ax.plot([], [], color="C3", lw=1.0, ls="--", label="L-C = S-C (grid)")
    if diagram.Mt[-1] > diagram.Mt[0]:   # one row has no extent in M_t to set
        ax.set_xlim(diagram.Mt[0], diagram.Mt[-1])
    ax.set_ylim(diagram.Qt[0], diagram.Qt[-1])
    ax.set_xlabel("$M_t$")
    ax.set_ylabel("$Q_t$")
    ax.set_title(title or f"Stability diagram ({len(diagram.Mt)} x {len(diagram.Qt)} points, "
                          f"P{diagram.resolution.degree} on {diagram.resolution.cells} cells)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    io.save_figure(fig, path)
    close(fig)
    return Path(path)
