"""Off-screen images of patterns: pyvista renders, matplotlib lays out, PNG written atomically.

pyvista draws each field off-screen from the mesh (the dolfinx Function, or the clipped disc
of a surface pattern) into an image whose pixels map exactly onto the drawn rectangle;
matplotlib lays the images out with axes, titles and colour bars. Dense = dark for v' (grey
scale, as in the paper); V', T', U' use a diverging map (red positive, blue negative). Every
panel shows its field divided by its largest modulus, so one colour bar serves every panel:
the eigenvector's amplitude is arbitrary in linear theory.

VTK renders through EGL (Mesa's llvmpipe, no X server). VTK and dolfinx both carry
std::regex code; once dolfinx is loaded (it makes its symbols global) VTK's annotation code
would bind to dolfinx's incompatible copy and abort, so VTK is imported with RTLD_DEEPBIND
(its own symbols first): see `_pyvista`. Import pyvista only through `_pyvista()`.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np

from fem_granular.core import InputError, RendererMissing
from fem_granular.patterns.fields import DENSE_DARK, DIVERGING, HEIGHT_LIGHT, LABELS, SurfacePattern, VerticalPattern, surface_field


def renderer_missing_reason(exc=None) -> str:
    py = ".".join(map(str, sys.version_info[:2]))
    return (f"pyvista/VTK cannot be imported on Python {py} ({exc}); VTK publishes binary "
            "wheels some time after a new Python release: the off-screen pattern images are "
            "skipped (`.venv/bin/pip install pyvista` once a wheel exists)")


def have_renderer() -> bool:
    """Whether pyvista and VTK are installed and an EGL library exists (without loading
    them): VTK's wheels render off-screen through EGL (Mesa's llvmpipe), and without libEGL
    they crash the process instead of raising."""
    import ctypes.util
    import importlib.util

    return (all(importlib.util.find_spec(m) is not None for m in ("pyvista", "vtkmodules"))
            and ctypes.util.find_library("EGL") is not None)


def _pyvista():
    """pyvista, off-screen, with VTK's libraries bound to their own C++ symbols."""
    import ctypes.util

    if ctypes.util.find_library("EGL") is None:
        raise RendererMissing("no EGL library for VTK's off-screen rendering (Debian: apt-get "
                              "install libegl1 libegl-mesa0 libgl1-mesa-dri): the pattern images "
                              "are skipped")
    flags = sys.getdlopenflags()
    try:
        sys.setdlopenflags((flags & ~os.RTLD_GLOBAL) | os.RTLD_DEEPBIND)
        import pyvista
        import vtkmodules.all  # noqa: F401  (every VTK library loaded now, under DEEPBIND)
    except ImportError as exc:
        raise RendererMissing(renderer_missing_reason(exc)) from None
    finally:
        sys.setdlopenflags(flags)
    pyvista.OFF_SCREEN = True
    # No display here: go straight to EGL (Mesa llvmpipe) instead of trying X first and
    # printing a warning for every window.
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    return pyvista


def colormap(field: str) -> str:
    return DENSE_DARK if field == "v" else DIVERGING


def _check_png(path) -> Path:
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise InputError(f"the image file name must end in .png, got {str(path)!r}")
    return path


def field_image(grid, cmap: str, bounds, pixels=(480, 480)) -> np.ndarray:
    """pyvista renders `grid` (point data "value" in [-1, 1]) off-screen, the camera framing
    exactly the rectangle bounds = (x0, x1, y0, y1): an RGB array whose pixels map linearly
    onto the rectangle (for imshow with extent = bounds)."""
    pv = _pyvista()
    x0, x1, y0, y1 = bounds
    plotter = pv.Plotter(off_screen=True, window_size=pixels, border=False)
    plotter.set_background("white")
    plotter.add_mesh(grid, scalars="value", cmap=cmap, clim=(-1.0, 1.0), show_scalar_bar=False,
                     lighting=False)
    plotter.view_xy()
    plotter.enable_parallel_projection()
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    plotter.camera.focal_point = (cx, cy, 0.0)
    plotter.camera.position = (cx, cy, 10.0 * max(x1 - x0, y1 - y0))
    plotter.camera.up = (0.0, 1.0, 0.0)
    # parallel_scale is half the viewport height in world units; the window has the
    # rectangle's aspect ratio, so the rectangle fills it.
    plotter.camera.parallel_scale = 0.5 * (y1 - y0)
    image = plotter.screenshot(return_img=True)
    plotter.close()
    return np.asarray(image)


def window_pixels(bounds, longest=480):
    """Window size with the aspect ratio of the rectangle bounds = (x0, x1, y0, y1)."""
    w, h = bounds[1] - bounds[0], bounds[3] - bounds[2]
    if w >= h:
        return (longest, max(2, int(round(longest * h / w))))
    return (max(2, int(round(longest * w / h))), longest)


def pattern_grid(pattern: VerticalPattern):
    """The pattern's mesh as a pyvista grid in (x / 2 lambda_x, Y), values scaled to
    [-1, 1] by the largest modulus; returns (grid, scale)."""
    pv = _pyvista()
    from fem_granular.core import compat

    cells, types, x = compat.vtk_mesh(pattern.function.function_space)
    x = np.array(x, dtype=float)
    x[:, 0] /= pattern.width
    grid = pv.UnstructuredGrid(cells, types, x)
    f = pattern.function.x.array.real
    scale = float(np.max(np.abs(f)))
    grid.point_data["value"] = f / scale if scale > 0 else f
    return grid, scale


# The moving surface's crest is drawn this far (in units of H) above Y = 1: the eigenvector's
# scale is arbitrary, so only the surface's shape and its phase against the field are shown.
SURFACE_DRAWN = 0.05


def _draw_surface(ax, pat: VerticalPattern, x_physical: bool):
    """The displaced free surface Y = 1 + Re{eta exp(i K X)}, its crest at SURFACE_DRAWN."""
    x = np.linspace(0.0, 1.0, 201)
    X = x * pat.width
    Ys = 1.0 + SURFACE_DRAWN * np.real(pat.eta * np.exp(1j * pat.K * X)) / abs(pat.eta)
    ax.plot(X if x_physical else x, Ys, color="k", lw=1.2,
            label=f"surface $1 + \\eta$ (crest drawn at {SURFACE_DRAWN:g} H)")
    ax.set_ylim(0.0, 1.0 + 2.5 * SURFACE_DRAWN)
    ax.legend(loc="lower right", fontsize=7, framealpha=0.85)


def render_vertical(patterns: list[VerticalPattern], path, titles=None, ncols: int = 3,
                    heading: str | None = None, pixels: int = 420,
                    x_physical: bool = False) -> Path:
    """Panels of vertical patterns (x / 2 lambda_x across, Y up) to one PNG: each field
    rendered by pyvista from the mesh function, laid out with axes and one colour bar.
    With x_physical the x axis is X itself, 0 to each pattern's width (patterns made with
    one common width show their different wavelengths side by side)."""
    import matplotlib.colors as mcolors
    from matplotlib import cm

    from fem_granular.core.files import save_figure
    from fem_granular.core.plotting import close, figure

    path = _check_png(path)
    if not patterns:
        raise InputError("nothing to render")
    n = len(patterns)
    ncols = min(ncols, n)
    nrows = math.ceil(n / ncols)
    # A lone panel gets more room: it is a figure of its own (CLI, figures 25-26).
    width, height = (4.6, 4.2) if n == 1 else (3.0, 3.2)
    fig, axes = figure(ncols=ncols, nrows=nrows, width=width, height=height, layout="constrained")
    bounds = (0.0, 1.0, 0.0, 1.0)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        pat = patterns[k]
        grid, _ = pattern_grid(pat)
        image = field_image(grid, colormap(pat.field), bounds, window_pixels(bounds, pixels))
        extent = (0.0, pat.width, 0.0, 1.0) if x_physical else bounds
        ax.imshow(image, extent=extent, origin="upper", interpolation="bilinear")
        ax.set_aspect("auto")
        ax.grid(False)
        if pat.eta is not None and abs(pat.eta) > 0:
            _draw_surface(ax, pat, x_physical)
        if not x_physical:
            ax.set_xticks([0.0, 0.5, 1.0])
        ax.set_yticks([0.0, 0.5, 1.0])
        if k % ncols:
            ax.set_yticklabels([])
        ax.set_title(titles[k] if titles else f"$K_x$ = {pat.K:g}", fontsize=9 if n > 1 else 10)
        if k + ncols >= n:  # nothing below: the bottom of its column
            ax.set_xlabel("$X$" if x_physical else r"$x / 2\lambda_x$" if pat.K > 0
                          else f"$X$ / {pat.width:g} (no X dependence)")
        else:
            ax.set_xticklabels([])
        if k % ncols == 0:
            ax.set_ylabel("$Y$")
    fields = sorted({p.field for p in patterns})
    for field in fields:
        label = LABELS[field]
        mappable = cm.ScalarMappable(norm=mcolors.Normalize(-1.0, 1.0), cmap=colormap(field))
        bar = fig.colorbar(mappable, ax=[a for a, p in zip(axes.flat, patterns) if p.field == field],
                           shrink=0.8, aspect=30)
        bar.set_label(f"${label}\\,/\\max|{label}|$" + ("   (dark = dense)" if field == "v" else ""))
    if heading:
        fig.suptitle(heading, fontsize=11)
    save_figure(fig, path)
    close(fig)
    return path


def _range(values) -> tuple[float, float]:
    lo, hi = float(np.min(values)), float(np.max(values))
    if not hi > lo:   # a uniform field (zero amplitude): any range shows it
        lo, hi = lo - 1.0, hi + 1.0
    return lo, hi


def surface_range(surface: SurfacePattern, pixels: int = 560) -> tuple[float, float]:
    """The range of p(v') / |v_e(1)| over the container on render_surface's pixel grid:
    the span of its colour bar."""
    R = surface.radius
    x = np.linspace(-R, R, int(pixels))
    X, Z = np.meshgrid(x, x)
    inside = np.hypot(X, Z) <= R
    scale = abs(surface.drawn_amplitude) or 1.0
    return _range(surface_field(surface.drawn_amplitude, surface.K, surface.pattern,
                                X[inside], Z[inside]) / scale)


def directions_panel(ax, surface: SurfacePattern) -> None:
    """Panel (a) of figures 22-24: the wave vectors K_j = K (cos theta_j, sin theta_j) of the
    superposed modes in the (K_x, K_z) plane, on the circle |K| = K (dashed). A standing
    wave is the sum of +K_j and -K_j: both arrows are drawn."""
    K = surface.K
    t = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(K * np.cos(t), K * np.sin(t), color="0.7", lw=0.8, ls="--", zorder=1)
    for j, theta in enumerate(surface.directions):
        c, s = math.cos(math.radians(theta)), math.sin(math.radians(theta))
        color = f"C{j}"
        for sign in (1.0, -1.0):
            ax.annotate("", xy=(sign * K * c, sign * K * s), xytext=(0.0, 0.0),
                        arrowprops=dict(arrowstyle="-|>", color=color, lw=1.6,
                                        shrinkA=0, shrinkB=0), zorder=3)
        label = f"$\\theta_{j + 1}$ = {theta:g}\N{DEGREE SIGN}"
        if abs(s) < 0.3:   # along K_x: above the shaft, clear of the arrow head and frame
            ax.text(0.55 * K * c, 0.06 * K, label, color=color, fontsize=8, ha="center",
                    va="bottom")
        else:
            ax.text(1.06 * K * c, 1.06 * K * s, label, color=color, fontsize=8, va="bottom",
                    ha="left" if c > 0.3 else "right" if c < -0.3 else "center")
    lim = 1.55 * K if K > 0 else 1.0      # K = 0 (the layer mode): no extent of its own
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.grid(False)
    ax.set_xlabel("$K_x$")
    ax.set_ylabel("$K_z$")
    n = len(surface.directions)
    ax.set_title(("(a) one direction: wave vectors" if n == 1 else
                  f"(a) the {n} superposed directions: wave vectors") + "\n"
                 f"$\\pm K_j$ on the circle $|K|$ = {K:g} (dashed)", fontsize=9)


def render_surface(surface: SurfacePattern, path, title: str | None = None,
                   pixels: int = 560) -> Path:
    """Figures 22-24: (a) the directions of the superposed modes (directions_panel), (b) the
    top view of the surface pattern in its round container (outside it nothing is drawn).
    The colour bar spans the values the pattern takes, p(v') / |v_e(1)|: -1 to 1 for
    stripes, -2 to 2 for squares, -1.5 to 3 for hexagons; for a moving surface the pattern
    of its height, p(eta) / |eta| (light = crest)."""
    import matplotlib.colors as mcolors
    from matplotlib import cm

    from fem_granular.core.files import save_figure
    from fem_granular.core.plotting import close, figure

    pv = _pyvista()
    path = _check_png(path)
    R = surface.radius
    n = int(pixels)
    h = 2 * R / (n - 1)
    grid = pv.ImageData(dimensions=(n, n, 1), spacing=(h, h, 1.0), origin=(-R, -R, 0.0))
    X, Z = grid.points[:, 0], grid.points[:, 1]
    amplitude = surface.drawn_amplitude
    scale = abs(amplitude)
    values = surface_field(amplitude, surface.K, surface.pattern, X, Z)
    values = values / scale if scale > 0 else values
    r = np.hypot(X, Z)
    lo, hi = _range(values[r <= R])
    # field_image draws [-1, 1]; the colour bar below carries the true range [lo, hi].
    grid.point_data["value"] = 2.0 * (values - lo) / (hi - lo) - 1.0
    grid.point_data["r"] = r
    disc = grid.clip_scalar(scalars="r", value=R, invert=True)
    disc.set_active_scalars("value")
    bounds = (-R, R, -R, R)
    # v': dark = dense; eta (a moving surface's height): light = crest
    cmap = DENSE_DARK if surface.drawn == "v" else HEIGHT_LIGHT
    image = field_image(disc, cmap, bounds, (pixels, pixels))
    fig, axes = figure(ncols=2, width=4.4, height=4.4, layout="constrained",
                       gridspec_kw={"width_ratios": [0.8, 1.25]})
    directions_panel(axes[0, 0], surface)
    ax = axes[0, 1]
    ax.imshow(image, extent=bounds, origin="upper", interpolation="bilinear")
    t = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(R * np.cos(t), R * np.sin(t), color="k", lw=1.5)
    ax.set_aspect("equal")
    ax.grid(False)
    ax.set_xlabel("$X$")
    ax.set_ylabel("$Z$")
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    mappable = cm.ScalarMappable(norm=mcolors.Normalize(lo, hi), cmap=cmap)
    bar = fig.colorbar(mappable, ax=ax, shrink=0.8, pad=0.03)
    if surface.drawn == "v":
        bar.set_label(r"$p(v')\,/\,|v_e(Y{=}1)|$   (dark = dense)")
        ax.set_title("(b) surface pattern, eq (21)", fontsize=9)
    else:
        bar.set_label(r"$p(\eta)\,/\,|\eta|$   (light = crest)")
        ax.set_title("(b) surface height, eq (21) with $\\eta$", fontsize=9)
    fig.suptitle(title or f"{surface.pattern}, K = {surface.K:g}", fontsize=10)
    save_figure(fig, path)
    close(fig)
    return path


def structured_grid(X: np.ndarray, Y: np.ndarray, values: np.ndarray):
    """A pyvista structured grid of points (X, Y) (2D arrays of one shape) with point data
    "value" (for field_image)."""
    pv = _pyvista()
    grid = pv.StructuredGrid(np.asarray(X, float), np.asarray(Y, float), np.zeros_like(X, float))
    grid.point_data["value"] = np.asarray(values, float).ravel(order="F")
    return grid
