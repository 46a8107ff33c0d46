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
