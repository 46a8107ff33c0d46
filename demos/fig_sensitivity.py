# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Sensitivities: how far the onset moves when a material parameter changes
#
# Not a figure of the paper; the question the paper cannot answer quickly: how much does
# the onset of instability move if the wall is slightly more elastic ($e_w$) or the
# particles are ($e_p$)? Two parts:
#
# (a) *Sensitivity map*: along the neutral curve of figure 8 (the critical $Q_{tc}(M_t)$
# where the dominant chief reaches $\Omega_r = 0$), $dQ_{tc}/de_w$ and $dQ_{tc}/de_p$.
# At a neutral point the chief satisfies $\Omega_r(K^*, Q_{tc}, p) = 0$ and, being a
# maximum over $K_x$ (or $K_x = 0$ by symmetry for set L), $\partial\Omega_r/\partial K = 0$;
# the implicit function theorem gives
# $dQ_{tc}/dp = -(\partial\Omega_r/\partial p)/(\partial\Omega_r/\partial Q_t)$, with the
# exact eigenvalue derivatives of fem_granular.eigen.sensitivities, as every zero of
# fem_granular.chiefs.neutral_curve carries them. Checked in this run: $\partial\Omega_r/\partial K$
# at the chiefs (should vanish), $dQ_{tc}/dM_t$ against the slope of the computed curve, and
# $dQ_{tc}/dp$ against the neutral point re-found at $p \pm h$ on two rows.
#
# (b) *Table* at the paper's points A $(3.0, 19.83)$, $K_x = 0.5$, and B $(4.75, 51.31)$,
# $K_x = 2.2$: $d\Omega/dp$ of the leading eigenvalue for $p$ = $K_x$, $M_t$, $Q_t$, $e_p$,
# $e_w$, $\phi'$, $\alpha$, $v_m$, beside a central finite difference (step $10^{-3}$
# relative, one Richardson extrapolation) and their relative difference.
#
# Run: `.venv/bin/python demos/fig_sensitivity.py [--out results/] [--quick]` (about 30 s,
# up to 70 s on a shared machine; `--quick` 20 s). The study: fem_granular.studies.
# sensitivity_map. Resolution: (a) the diagram's (P4 on 16 cells, grading 3; zeros to 1e-6 in
# $Q_t$); (b) the default of `eig` (P3 on 48 cells).

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import sensitivity_map as study
from fem_granular.studies.verdicts import markdown, table

L = study.LABELS
# -


def segments(rows):
    """Runs of consecutive rows on the same set (the sensitivity jumps where the neutral
    point changes set, at the L/S dividing point)."""
    out = []
    for r in rows:
        if out and out[-1][-1]["set"] == r["set"]:
            out[-1].append(r)
        else:
            out.append([r])
    return out


def plot(data, path):
    m = data["map"]
    rows = [r for r in m["rows"] if r["Qt"] is not None]
    fig, axes = figure(ncols=2, width=5.2, height=4.4)
    ax = axes[0, 0]
    pts = sorted([(r["Mt"], r["Qt"]) for r in rows] + [(d["Mt"], d["Qt"]) for d in m["dividing"]])
    ax.plot([p[0] for p in pts], [p[1] for p in pts], "k-", lw=1.2)
    for s, marker in (("L", "o"), ("S", "s")):
        of_set = [r for r in rows if r["set"] == s]
        if of_set:
            ax.plot([r["Mt"] for r in of_set], [r["Qt"] for r in of_set], marker, mfc="w",
                    mec="k", ms=6, label=f"set {s} chief at $\\Omega_r = 0$")
    for i, d in enumerate(m["dividing"]):
        ax.plot([d["Mt"]], [d["Qt"]], "D", color="C3", ms=6,
                label="L/S dividing point" if i == 0 else None)
    ax.set(xlabel="$M_t$", ylabel="$Q_{tc}$ (neutral, figure 8)", title="(a) neutral curve")
    ax.legend(loc="upper left")
    ax = axes[0, 1]
    for p, color in (("ew", "C0"), ("ep", "C1")):
        for k, seg in enumerate(segments(rows)):
            ax.plot([r["Mt"] for r in seg], [r["dQt"][p] for r in seg],
                    "-" + ("o" if seg[0]["set"] == "L" else "s"), color=color, mfc="w", ms=5,
                    lw=1.2, label=f"$dQ_{{tc}}/d{L[p].replace('_', '_{')}}}$" if k == 0 else None)
    for s, marker in (("L", "o"), ("S", "s")):
        ax.plot([], [], marker, mfc="w", mec="k", ms=5, label=f"set {s}")
    checked = [c for c in m["checks"] if c["fd"] is not None]
    for c in checked:
        ax.plot([c["Mt"]], [c["fd"]], "x", color="k", ms=8)
    if checked:
        ax.plot([], [], "x", color="k", label=f"neutral point re-found at $p \\pm {study.FD_H:g}$")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set(xlabel="$M_t$", ylabel="$dQ_{tc}/dp$", title="(b) sensitivity of the onset")
    ax.legend(loc="lower left")
    files.save_figure(fig, path)
    close(fig)


def checks_table(m) -> str:
    rows = [[f"dQ_tc/d{L[c['param']]}", f"{c['Mt']:g}", c["set"], f"{c['exact']:.6g}",
             "not found (the chief vanished)" if c["fd"] is None else f"{c['fd']:.6g}",
             "-" if c["fd"] is None else f"{study.rel(c['exact'], c['fd']):.1e}"]
            for c in m["checks"]]
    return table(["derivative", "M_t", "set", "theorem", f"re-found at p +- {study.FD_H:g} and "
                  f"+- {study.FD_H / 2:g} (Richardson)", "relative difference"], rows)


def derivatives_table(t) -> str:
    def c(z):
        return f"{z.real:+.6e} {z.imag:+.6e}i"

    return table(["point", "p", "dOmega/dp (exact)", "central difference", "relative difference"],
                 [[name, L[p], c(v), c(d["fd"][p]), f"{study.rel(v, d['fd'][p]):.1e}"]
                  for name, d in t["points"].items() for p, v in d["exact"].items()])


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.compute(quick=quick)
    plot(data, out / "fig_sensitivity.png")
    m, t = data["map"], data["table"]
    files.write_csv(out / "fig_sensitivity.csv",
                    ["Mt", "Qt_c", "set", "K", "dOmega_r_dQt", "dQtc_dMt", "dQtc_dew", "dQtc_dep"],
                    [[r["Mt"], r["Qt"], r["set"], r["K"], r["dOmega_r_dQt"], r["dQt"]["Mt"],
                      r["dQt"]["ew"], r["dQt"]["ep"]] for r in m["rows"] if r["Qt"] is not None])
    res, tres = m["resolution"], t["resolution"]
    A, B = t["points"]["A"], t["points"]["B"]
    lines = [
        "## Sensitivities of the onset and of the leading eigenvalue (issue 14)", "",
        "![fig_sensitivity](fig_sensitivity.png)", "",
        f"Data: `fig_sensitivity.csv`. (a) Neutral curve on {len(m['rows'])} values of M_t "
        f"({m['rows'][0]['Mt']:g}-{m['rows'][-1]['Mt']:g}; "
        f"{sum(r['Qt'] is not None for r in m['rows'])} with a neutral point), zeros by brentq "
        f"to {study.XTOL:g} in Q_t, P{res.degree} on {res.cells} cells: "
        f"{m['runtime_curve_s']:.1f} s for the curve with the exact derivatives at every zero "
        "and its L/S dividing points (fem_granular.chiefs.neutral_curve). dQ_tc/dp = "
        "-(dOmega_r/dp) / (dOmega_r/dQ_t) at the chief (implicit function theorem). Checks "
        "in this run:", "", checks_table(m), "",
        f"(b) dOmega/dp of the leading eigenvalue, P{tres.degree} on {tres.cells} cells, "
        f"{t['runtime_s']:.1f} s with the finite differences: A (M_t, Q_t) = ({A['Mt']:g}, "
        f"{A['Qt']:g}) at K_x = {A['K']:g} (Omega = {A['omega'].real:+.6f} "
        f"{A['omega'].imag:+.6f}i), B ({B['Mt']:g}, {B['Qt']:g}) at K_x = {B['K']:g} (Omega = "
        f"{B['omega'].real:+.6f} {B['omega'].imag:+.6f}i). Central differences: step "
        f"{study.FD_STEP:g} relative, Richardson-extrapolated.", "", derivatives_table(t), "",
        "Claims:", "", markdown(study.verdicts(data)), "",
        f"Study total {data['runtime_s']:.1f} s."]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
