"""The diagram's outputs: DIR/diagram.csv, DIR/diagram.json and DIR/fig08.png (a caller may
ask for fewer). The data files are replaced together (written to temporary names in DIR
first, then renamed: never a new CSV beside an old JSON); the figure never costs them: a
degenerate grid is drawn as a line plot (line_figure), and if drawing fails the data files
are written all the same and the old figure removed. And the figure itself (paper fig 8):
the contours of Omega_r of both chiefs and, when the diagram carries them
(fem_granular.diagram.curves), the root-found curves."""

from __future__ import annotations

import contextlib
import json
import math
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.paper import POINT_A, POINT_B
from fem_granular.core import InputError
from fem_granular.diagram.sweep import Diagram

OUTPUT_NAMES = ("diagram.csv", "diagram.json", "fig08.png")


def check_writable(directory, what="--out"):
    """Check (files.check_output) and create `directory` before any computation, so an
    unwritable output fails at once (InputError)."""
    directory = files.check_output(directory, what=what, directory=True)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{what} {directory} is not writable ({exc.strerror or exc})") from None
    return directory


def write_outputs(diagram: Diagram, out, names=OUTPUT_NAMES, notes: list | None = None
                  ) -> list[Path]:
    """The outputs `names` (of OUTPUT_NAMES: diagram.csv, diagram.json, fig08.png; default
    all three) in `out`; returns those written. The data files are replaced together; the
    figure never costs the data: a grid with one M_t or one Q_t is drawn as a line plot
    (line_figure), a grid without any computed point is not drawn, each with a note appended
    to `notes`; if drawing fails all the same, the data files are still written, the old
    figure is removed (it would show other data) and OutputError says so."""
    from fem_granular.core.errors import OutputError
    from fem_granular.diagram import line_figure

    out = Path(out)
    unknown = set(names) - set(OUTPUT_NAMES)
    if unknown:
        raise ValueError(f"unknown diagram outputs {sorted(unknown)}")
    names = [n for n in OUTPUT_NAMES if n in names]
    notes = [] if notes is None else notes
    # Everything that can fail (a non-finite number) happens before any rename.
    text = json.dumps(diagram.as_dict(), indent=1, allow_nan=False) + "\n"
    written, failure = [], None
    with contextlib.ExitStack() as stack:
        # files.atomic_path renames each temporary file when the stack unwinds, after the
        # body has written them all; an exception removes them all instead.
        tmps = {n: stack.enter_context(files.atomic_path(out / n))
                for n in names if n != "fig08.png"}
        if "diagram.csv" in tmps:
            files.write_csv(tmps["diagram.csv"], Diagram.CSV_HEADER, diagram.csv_rows())
        if "diagram.json" in tmps:
            tmps["diagram.json"].write_text(text)
        written += [out / n for n in tmps]
        if "fig08.png" in names:
            try:
                if not any(r["status"] == "ok" for row in diagram.points for r in row):
                    notes.append("no point was computed: fig08.png not drawn")
                    _remove_stale(out / "fig08.png")
                else:
                    with files.atomic_path(out / "fig08.png") as tmp:
                        if line_figure.degenerate(diagram):
                            notes.append(line_figure.describe(diagram))
                            line_figure.plot_line(diagram, tmp)
                        else:
                            plot_fig08(diagram, tmp)
                    written.append(out / "fig08.png")
            except (OutputError, KeyboardInterrupt):
                raise
            except Exception as exc:  # noqa: BLE001 (a plotting bug must not lose the data)
                failure = exc
                _remove_stale(out / "fig08.png")
    if failure is not None:
        raise OutputError(f"drawing fig08.png failed ({type(failure).__name__}: {failure}); "
                          f"{' and '.join(str(p.name) for p in written) or 'nothing'} "
                          f"written in {out}, fig08.png removed")
    return [out / n for n in names if out / n in written]


def _remove_stale(path: Path):
    with contextlib.suppress(FileNotFoundError):
        path.unlink()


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


LEVELS = [-0.4, -0.2, -0.1, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0]
# Line styles of the root-found curves (paper: L-C zero thick, S-C zero thin, divide thin
# dashed, set-S boundary heavy dashed, only-S zone heavy dash-dotted).
STYLE = {
    "L_zero": dict(color="k", lw=2.8, ls="-", label=r"L-C $\Omega_r = 0$"),
    "S_zero": dict(color="navy", lw=1.3, ls="-", label=r"S-C $\Omega_r = 0$"),
    "divide": dict(color="C3", lw=1.3, ls=(0, (5, 3)), label="L-C = S-C (mode divide)"),
    "S_boundary": dict(color="darkgreen", lw=2.6, ls=(0, (7, 3)),
                       label="set S begins (heavy dashed)"),
    "only_S": dict(color="purple", lw=2.6, ls="-.", label="only set S (heavy dash-dot)"),
    "S_short": dict(color="darkorange", lw=1.6, ls=":", label=r"S-C reaches $K_x = 4$"),
}
# Drawn heavy first, thin on top, so a thin curve is never hidden under a heavy one.
ORDER = ("S_boundary", "only_S", "L_zero", "S_zero", "S_short", "divide")
_SCALE = (3.5, 130.0)      # axis spans used to measure distances in the plane


class _Placer:
    """Label positions kept apart from each other, from markers and from the frame, in
    axis-fraction units."""

    def __init__(self, xlim, ylim):
        self.xlim, self.ylim, self.taken, self.soft = xlim, ylim, [], []

    def frac(self, x, y):
        return ((x - self.xlim[0]) / (self.xlim[1] - self.xlim[0]),
                (y - self.ylim[0]) / (self.ylim[1] - self.ylim[0]))

    def score(self, x, y, box=(0.02, 0.012)):
        """How far the box (half-widths in axis fractions) centred at (x, y) keeps from every
        taken point and the frame (negative: it overlaps one)."""
        u, v = self.frac(x, y)
        du, dv = box
        edge = min(u - du, 1 - u - du, v - dv, 1 - v - dv)
        if edge < 0.01:
            return -1.0
        near = min((max(abs(u - a) - du, abs(v - b) - dv) for a, b in self.taken), default=1.0)
        # A label may touch a curve (soft points) but not a marker or another label.
        soft = min((max(abs(u - a) - du, abs(v - b) - dv) for a, b in self.soft), default=1.0)
        return min(near, soft + 0.015, edge)

    def best(self, candidates, need=0.01, box=(0.02, 0.012)):
        if not candidates:
            return None
        x, y = max(candidates, key=lambda p: self.score(*p, box=box))
        if self.score(x, y, box=box) < need:
            return None
        self.take(x, y)
        return x, y

    def take(self, x, y):
        self.taken.append(self.frac(x, y))


def _level_segments(cs):
    """Per level, the vertex arrays of its lines (matplotlib >= 3.8: one Path per level,
    split at its moves; before: ContourSet.allsegs)."""
    paths = cs.get_paths() if hasattr(cs, "get_paths") else None
    if paths is not None and len(paths) == len(cs.levels):
        return [p.to_polygons(closed_only=False) for p in paths]
    return cs.allsegs


def _level_colours(cs):
    """The line colour of each level (matplotlib >= 3.8: ContourSet.get_edgecolor; before:
    one collection per level)."""
    try:
        colours = list(cs.get_edgecolor())
        if len(colours) == len(cs.levels):
            return colours
    except (AttributeError, TypeError):
        pass
    try:
        return [c.get_edgecolor()[0] for c in cs.collections]
    except (AttributeError, IndexError):
        return ["0.2"] * len(cs.levels)


def _label_contours(ax, cs, placer, fmt):
    """One label per level, where it is furthest from the other labels and the markers:
    drawn as text on a white box along the line, not with ax.clabel, whose placement of
    manual labels differs between matplotlib releases (and fails on some)."""
    colours = _level_colours(cs)
    for level, segs, colour in zip(cs.levels, _level_segments(cs), colours):
        pts = [tuple(p) for seg in segs if len(seg) > 3 for p in seg[1:-1]]
        pos = placer.best(pts)
        if pos is None:
            continue
        # the line's direction at the label, in display coordinates, for the rotation
        seg = min((s for s in segs if len(s) > 3),
                  key=lambda s: min(abs(s[:, 0] - pos[0]) + abs(s[:, 1] - pos[1])))
        k = int(min(range(1, len(seg) - 1),
                    key=lambda i: abs(seg[i, 0] - pos[0]) + abs(seg[i, 1] - pos[1])))
        (x0, y0), (x1, y1) = ax.transData.transform([seg[k - 1], seg[k + 1]])
        angle = math.degrees(math.atan2(y1 - y0, x1 - x0))
        if angle > 90:
            angle -= 180
        elif angle < -90:
            angle += 180
        ax.text(pos[0], pos[1], fmt % level, fontsize=7, color=colour, rotation=angle,
                rotation_mode="anchor", ha="center", va="center", zorder=6,
                bbox={"facecolor": "white", "edgecolor": "none", "pad": 0.6})


def label_contours(ax, contour_sets, avoid=(), fmt="%g"):
    """Each level of `contour_sets` labelled once along its line, clear of the other labels
    and of the points `avoid` (data coordinates: markers and their annotations), as in
    figure 8; call it once the axes' limits are final."""
    placer = _Placer(ax.get_xlim(), ax.get_ylim())
    for x, y in avoid:
        placer.take(x, y)
    for cs in contour_sets:
        _label_contours(ax, cs, placer, fmt)


def _regions(diagram):
    """Grid masks of the labelled regions."""
    n, m = len(diagram.Mt), len(diagram.Qt)
    masks = {k: np.zeros((n, m), bool) for k in ("stable", "layer", "stationary", "onlyS",
                                                 "noS")}
    for i in range(n):
        for j in range(m):
            c = diagram.chiefs(i, j)
            if c is None or c.dominant is None:
                continue
            if c.dominant.re < 0:
                masks["stable"][i, j] = True
            elif c.L is None:
                masks["onlyS"][i, j] = True
            else:
                masks["layer" if c.dominant.set == "L" else "stationary"][i, j] = True
            if c.S is None and c.L is not None:
                masks["noS"][i, j] = True       # overlaps the others: labelled last
    return masks


REGION_TEXT = {"stable": "stable", "layer": "layer mode\n(L-C dominant)",
               "noS": "no set S", "stationary": "stationary mode\n(S-C dominant)",
               "onlyS": "only set S"}


def _take_box(placer, x, y, du=0.07, dv=0.035):
    """Mark a text box's footprint (about 0.14 x 0.07 of the axes) as taken."""
    u, v = placer.frac(x, y)
    placer.taken += [(u + a * du, v + b * dv) for a in (-1, 0, 1) for b in (-1, 0, 1)]


def _label_short(ax, diagram, short, K_S, placer):
    """The hatched cells: what they are, with the range of K_x there."""
    Ks = K_S[short]
    i, j = np.argwhere(short)[len(Ks) // 2]
    x, y = float(diagram.Mt[i]), float(diagram.Qt[j])
    u, v = placer.frac(x, y)
    tx = x + 0.16 * (diagram.Mt[-1] - diagram.Mt[0])
    ax.annotate(f"only set S: S-C at\n$K_x$ = {Ks.min():.1f}-{Ks.max():.1f} (> 4)", (x, y),
                xytext=(tx, y), fontsize=8, ha="left", va="center", zorder=6,
                arrowprops=dict(arrowstyle="->", color="k", lw=0.8),
                bbox=dict(boxstyle="round,pad=0.2", fc="w", ec="0.6", alpha=0.9))
    _take_box(placer, tx + 0.06 * (diagram.Mt[-1] - diagram.Mt[0]), y)


def _label_regions(ax, diagram, placer):
    X, Y = np.meshgrid(diagram.Mt, diagram.Qt, indexing="ij")
    for name, mask in _regions(diagram).items():
        if mask.sum() < 3:
            continue
        inside = np.argwhere(mask)
        outside = np.argwhere(~mask)

        def depth(ij):
            i, j = ij
            if not len(outside):
                return 1.0
            return float(np.min(np.hypot((X[i, j] - X[tuple(outside.T)]) / _SCALE[0],
                                         (Y[i, j] - Y[tuple(outside.T)]) / _SCALE[1])))

        # The deeper half of the region, then the place furthest from everything drawn.
        depths = [depth(ij) for ij in inside.tolist()]
        deep = [(X[i, j], Y[i, j]) for (i, j), dd in zip(inside.tolist(), depths)
                if dd >= 0.5 * max(depths)]
        pos = placer.best(deep, need=0.005, box=(0.07, 0.035))
        if pos is not None:
            ax.text(*pos, REGION_TEXT[name], fontsize=8, ha="center", va="center",
                    style="italic", zorder=6,
                    bbox=dict(boxstyle="round,pad=0.2", fc="w", ec="0.6", alpha=0.85))
            _take_box(placer, *pos)


def plot_fig08(diagram: Diagram, path, title=None, extra=None, paper=None):
    """Fig 8: contours of Omega_r of the L chief (thick grey) and the S chief (thin blue)
    where each exists; the root-found curves of diagram.curves (STYLE), or, without them,
    the grid's neutral and L/S contours; the grid cells whose S chief lies beyond K_x = 4
    (hatched); region labels; points A and B; `paper`: [(M_t, Q_t, text)] of the paper's
    quoted critical points (open diamonds); `extra(ax)` draws more."""
    from fem_granular.core.plotting import close, figure

    fig, axes = figure(width=8.6, height=6.4)
    ax = axes[0, 0]
    xlim = (float(diagram.Mt[0]), float(diagram.Mt[-1]))
    if xlim[1] <= xlim[0]:        # one row has no extent in M_t to set
        xlim = (xlim[0] - 0.5, xlim[0] + 0.5)
    ylim = (float(diagram.Qt[0]), float(diagram.Qt[-1]))
    placer = _Placer(xlim, ylim)
    for name, (m, q) in (("A", POINT_A), ("B", POINT_B)):
        placer.take(m, q)
        placer.take(m + 0.08, q + 5)
    for m, q, _ in paper or ():
        placer.take(m, q)
    X, Y = np.meshgrid(diagram.Mt, diagram.Qt, indexing="ij")
    L, S, K_S = diagram.field("L"), diagram.field("S"), diagram.field("K_S")
    short = np.ma.filled(K_S > 4.0, False) if K_S.count() else np.zeros(X.shape, bool)
    if short.sum() and len(diagram.Mt) > 1:
        ax.contourf(X, Y, short.astype(float), levels=[0.5, 1.5], colors="none",
                    hatches=["///"], zorder=1)
    sets = []
    if L.count() > 3 and len(diagram.Mt) > 1:
        sets.append((ax.contour(X, Y, L, levels=LEVELS, colors="0.5", linewidths=2.0,
                                linestyles="solid"), "L"))
    if S.count() > 3 and len(diagram.Mt) > 1:
        sets.append((ax.contour(X, Y, S, levels=LEVELS, colors="C0", linewidths=0.8,
                                linestyles="solid"), "S"))
    curves = diagram.curves
    handles = []
    if curves:
        for name in ("L_zero", "S_zero"):
            pts = [p for line in curves.get("curve_paths", {}).get(name, []) if len(line) > 3
                   for p in line[1:-1]]
            pos = placer.best([tuple(p) for p in pts])
            if pos is not None:
                ax.text(*pos, "0", color=STYLE[name]["color"], fontsize=8, ha="center",
                        va="center", zorder=5, bbox=dict(boxstyle="round,pad=0.1", fc="w",
                                                         ec="none"))
        for name in ORDER:
            st = dict(STYLE[name])
            label = st.pop("label")
            paths = curves.get("curve_paths", {}).get(name, [])
            for k, pts in enumerate(paths):
                pts = np.asarray(pts, float)
                if len(pts) > 1:
                    ax.plot(pts[:, 0], pts[:, 1], zorder=3, **st)
                else:
                    ax.plot(pts[:, 0], pts[:, 1], "o", ms=5, color=st["color"], zorder=3)
            if paths and name == "S_short":
                handles.append(ax.plot([], [], "o", ms=5, color=st["color"], label=label)[0])
            elif paths:
                handles.append(ax.plot([], [], label=label, **st)[0])
        for polylines in curves.get("curve_paths", {}).values():
            for line in polylines:       # labels keep clear of the curves
                for m, q in line:
                    placer.soft.append(placer.frac(m, q))
    else:
        dom = diagram.field("dominant")
        if dom.count() > 3 and len(diagram.Mt) > 1 and dom.min() < 0 < dom.max():
            ax.contour(X, Y, dom, levels=[0.0], colors="k", linewidths=2.2)
            handles.append(ax.plot([], [], color="k", lw=2.2, label="neutral (grid)")[0])
        gap = L - S
        if gap.count() > 3 and len(diagram.Mt) > 1 and gap.min() < 0 < gap.max():
            ax.contour(X, Y, gap, levels=[0.0], colors="C3", linewidths=1.0, linestyles="--")
            handles.append(ax.plot([], [], color="C3", lw=1.0, ls="--",
                                   label="L-C = S-C (grid)")[0])
    _label_regions(ax, diagram, placer)
    if short.sum():
        _label_short(ax, diagram, short, K_S, placer)
    for cs, which in sets:
        _label_contours(ax, cs, placer, "%g")
    for name, (m, q) in (("A", POINT_A), ("B", POINT_B)):
        ax.plot([m], [q], "*", color="gold", mec="k", ms=13, zorder=8)
        ax.annotate(name, (m, q), textcoords="offset points", xytext=(6, 6), fontsize=11,
                    weight="bold", zorder=8,
                    bbox=dict(boxstyle="round,pad=0.1", fc="w", ec="none", alpha=0.8))
    if paper:
        pts = [(m, q) for m, q, _ in paper if (m, q) not in (POINT_A, POINT_B)]
        if pts:
            ax.plot(*zip(*pts), "D", mfc="none", mec="m", ms=7, mew=1.5, zorder=7)
        handles.append(ax.plot([], [], "D", mfc="none", mec="m", ms=7, mew=1.5,
                               label="paper's critical points (text)")[0])
    if extra is not None:
        extra(ax)
    handles = [ax.plot([], [], color="0.5", lw=2.0, label=r"$\Omega_r$ of L-C")[0],
               ax.plot([], [], color="C0", lw=0.8, label=r"$\Omega_r$ of S-C")[0]] + handles
    if short.sum():
        from matplotlib.patches import Patch

        handles.append(Patch(fc="none", ec="k", hatch="///", lw=0,
                             label=r"S-C beyond $K_x = 4$ (grid)"))
    handles.append(ax.plot([], [], "*", color="gold", mec="k", ms=11, label="points A, B")[0])
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_xlabel("$M_t$")
    ax.set_ylabel("$Q_t$")
    ax.set_title(title or f"Stability diagram ({len(diagram.Mt)} x {len(diagram.Qt)} points, "
                          f"P{diagram.resolution.degree} on {diagram.resolution.cells} cells)")
    ax.legend(handles=handles + [h for h in ax.get_legend_handles_labels()[0]
                                 if h not in handles],
              loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    files.save_figure(fig, path)
    close(fig)
    return Path(path)
