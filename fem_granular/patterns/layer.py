"""Images of the (X, Y) layer's evolution: v and T* over the moving layer with the velocity as
arrows and the free surface drawn, one PNG per kept state, an animation, the final state.

The fields come sampled on a regular grid of the reference coordinates (X, s) with the
physical height of every point (fem_granular.evolve.layer2d_sample), so each image shows the
layer as it is: the surface at its height, every point where it has moved to. pyvista renders
the colours (the sampled grid as a structured grid), matplotlib lays them out with the arrows,
the surface, axes and colour bars. Colour ranges are fixed over the run (a change of colour
is a change of the field); dense = dark for v, as in the paper.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.patterns.fields import DENSE_DARK
from fem_granular.patterns.rendering import window_pixels, field_image, structured_grid

TEMPERATURE = "magma"
MAX_FRAMES = 60          # images of the animation (evenly spaced among the kept states)
ARROWS = (24, 8)         # velocity arrows across X and up the layer


def _ranges(frames):
    v = [f["v"] for _, f in frames]
    T = [f["T"] for _, f in frames]
    return (min(map(np.min, v)), max(map(np.max, v))), (min(map(np.min, T)), max(map(np.max, T)))


def _scaled(values, lo, hi):
    return 2.0 * (values - lo) / (hi - lo) - 1.0 if hi > lo else np.zeros_like(values)


def draw_frame(path, t: float, f: dict, ranges, title: str = "", pixels: int = 520) -> Path:
    """One state: v (top) and T* (bottom) over the layer, velocity arrows, surface."""
    import matplotlib.colors as mcolors
    from matplotlib import cm

    from fem_granular.core.plotting import close, figure

    L = float(f["L"])
    X = np.broadcast_to(f["X"][:, None], f["Y"].shape)
    Y = f["Y"]
    # the samples stop short of X = L (the periodic edge): the image closes the period with
    # a copy of X = 0, the arrows are drawn on the samples themselves
    closed = {k: np.concatenate([f[k], f[k][:1]]) for k in ("v", "T", "Y")}
    Xc = np.broadcast_to(np.append(f["X"], L)[:, None], closed["Y"].shape)
    top = float(np.max(Y)) * 1.04
    bounds = (0.0, L, 0.0, top)
    fig, axes = figure(nrows=2, ncols=1, width=7.0, height=3.0, layout="constrained")
    for ax, (name, cmap, (lo, hi), label) in zip(axes[:, 0], (
            ("v", DENSE_DARK, ranges[0], "$v$ (dark = dense)"),
            ("T", TEMPERATURE, ranges[1], "$T^*$"))):
        grid = structured_grid(Xc, closed["Y"], _scaled(closed[name], lo, hi))
        image = field_image(grid, cmap, bounds, window_pixels(bounds, pixels))
        ax.imshow(image, extent=bounds, origin="upper", interpolation="bilinear")
        ax.set_aspect("auto")
        ax.grid(False)
        ax.plot(Xc[:, -1], closed["Y"][:, -1], color="C0", lw=1.3, label="free surface")
        i = np.linspace(0, Y.shape[0] - 1, ARROWS[0]).astype(int)
        j = np.linspace(1, Y.shape[1] - 2, ARROWS[1]).astype(int)
        U, V = f["U"][np.ix_(i, j)], f["V"][np.ix_(i, j)]
        speed = float(np.max(np.hypot(U, V)))
        if speed > 0:
            ax.quiver(X[np.ix_(i, j)], Y[np.ix_(i, j)], U / speed, V / speed, color="C2",
                      scale=30, width=0.003, label=f"velocity (longest {speed:.2g})")
        ax.set_xlim(0.0, L)
        ax.set_ylim(0.0, top)
        ax.set_ylabel("$Y$")
        mappable = cm.ScalarMappable(norm=mcolors.Normalize(lo, hi), cmap=cmap)
        fig.colorbar(mappable, ax=ax, shrink=0.9, aspect=20).set_label(label)
    # title and one legend above the plots, where they hide no arrow and no part of the field
    top_ax = axes[0, 0]
    top_ax.set_title(f"{title}   t = {t:.4g}" if title else f"t = {t:.4g}", loc="left",
                     fontsize=10)
    top_ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, fontsize=7,
                  frameon=False, borderaxespad=0.2)
    axes[0, 0].set_xticklabels([])
    axes[1, 0].set_xlabel("$X$")
    files.save_figure(fig, path)
    close(fig)
    return Path(path)


def write_images(out, frames, title: str = "") -> dict:
    """DIR/frames/frame_NNN.png, DIR/animation.gif and DIR/final_state.png from the run's
    kept states [(t, sampled fields)]; returns their paths."""
    from PIL import Image

    out = Path(out)
    ranges = _ranges(frames)
    keep = np.unique(np.linspace(0, len(frames) - 1, min(MAX_FRAMES, len(frames))).astype(int))
    frame_dir = out / "frames"
    frame_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, i in enumerate(keep):
        t, f = frames[i]
        paths.append(draw_frame(frame_dir / f"frame_{k:03d}.png", t, f, ranges, title, pixels=360))
    images = [Image.open(p).convert("P", palette=Image.ADAPTIVE) for p in paths]
    gif = out / "animation.gif"
    with files.atomic_path(gif) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=120,
                       loop=0)
    final = draw_frame(out / "final_state.png", *frames[-1], ranges, title)
    return {"frames": str(frame_dir), "animation": str(gif), "final_state": str(final)}
