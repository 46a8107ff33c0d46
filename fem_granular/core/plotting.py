"""Matplotlib set-up shared by the demos: the Agg backend (off-screen) and one style."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

plt.rcParams.update({
    "figure.figsize": (6.0, 4.2),
    "axes.grid": True,
    "grid.alpha": 0.3,
    "font.size": 10,
    "legend.fontsize": 8,
    "lines.linewidth": 1.4,
})


def figure(ncols=1, nrows=1, width=6.0, height=4.2, **kw):
    return plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False, **kw)


def close(fig):
    plt.close(fig)


def plot_dispersion(result, path, title=""):
    """Omega_r and |Omega_i| of the leading eigenvalue against K_x, chiefs marked (set L
    circle, set S square), as in the paper's figure 9."""
    from fem_granular.core import files

    fig, axes = figure(height=5.2)
    ax = axes[0, 0]
    K = result.K
    re = [e.re for e in result.leading]
    im = [abs(e.im) for e in result.leading]
    ax.plot(K, re, color="C0", label=r"$\Omega_r$")
    ax.set_xlabel("$K_x$")
    ax.set_ylabel(r"$\Omega_r$", color="C0")
    ax.axhline(0.0, color="0.5", lw=0.8)
    for c in result.chiefs:
        marker = "o" if c.set == "L" else "s"
        ax.plot([c.K], [c.eigenvalue.re], marker, mfc="none", mec="k", ms=9,
                label=f"chief {c.set} ({c.kind}), K = {c.K:.3f}")
    twin = ax.twinx()
    twin.plot(K, im, color="C1", ls="--", label=r"$|\Omega_i|$")
    twin.set_ylabel(r"$|\Omega_i|$", color="C1")
    twin.grid(False)
    lines, labels = ax.get_legend_handles_labels()
    l2, lab2 = twin.get_legend_handles_labels()
    ax.legend(lines + l2, labels + lab2, loc="best")
    ax.set_title(title)
    files.save_figure(fig, path)
    close(fig)
