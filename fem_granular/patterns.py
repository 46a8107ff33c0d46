"""Patterns of the perturbations (paper sections 5 and 6): on a 2D (X, Y) mesh, and at the surface.

Vertical patterns. A mode q'(X, Y) = Re{phi_e(Y) exp(i K_x X)} of one field (v', V', T'
or U') is carried as a dolfinx Function on a quadrilateral mesh of [0, 2 lambda_x] x [0, 1]
in (X, physical height Y), lambda_x = 2 pi / K_x, interpolated at the mesh's dof
coordinates from the 1D eigenvector (Mode.fields at their Y). The eigenvectors are
normalised reproducibly (unit L2 norm, v' real and positive where its modulus is largest),
so a standing wave, whose phi_e is real, gives v' = v_e(Y) cos(K_x X): symmetric about
x / 2 lambda_x = 0.5; a travelling wave's phase varies with Y and is not. For K_x = 0 (the
layer mode) there is no X dependence and no wavelength: the mesh gets the fixed width
LAYER_MODE_WIDTH. Patterns are written as XDMF (+ HDF5) for ParaView; this dolfinx build
has no ADIOS2, so no VTX.

Surface patterns (eq 21). The dominant mode superposed in one, two or three directions,
p(v') = Re{v_e(1) sum_j exp(i K (X cos theta_j + Z sin theta_j))}, theta_j = 0 (stripes),
0 and 90 degrees (squares), 0, 60 and 120 degrees (hexagons), seen from above in a round
container: only the disc of radius `radius` carries values.

Rendering: pyvista draws each field off-screen from the mesh (the dolfinx Function, or the
clipped disc of a surface pattern) into an image whose pixels map exactly onto the drawn
rectangle; matplotlib lays the images out with axes, titles and colour bars, and the PNG is
written atomically. Dense = dark for v' (grey scale, as in the paper); V', T', U' use a
diverging map (red positive, blue negative). Every panel shows its field divided by its
largest modulus, so one colour bar serves every panel: the eigenvector's amplitude is
arbitrary in linear theory.

VTK and dolfinx both carry std::regex code; once dolfinx is loaded (it makes its symbols
global) VTK's annotation code would bind to dolfinx's incompatible copy and abort, so VTK is
imported with RTLD_DEEPBIND (its own symbols first): see `_pyvista`.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from .errors import InputError, RendererMissing, SolverError
from .io import atomic_path

# Pattern field names (CLI) -> eigenvector field names (StabilityProblem).
FIELDS = {"v": "nu", "V": "V", "T": "T", "U": "U", "W": "W"}
LABELS = {"v": "v'", "V": "V'", "T": "T'", "U": "U'", "W": "W'"}
# X-extent of the mesh for K_x = 0, where the mode has no wavelength (any width shows it).
LAYER_MODE_WIDTH = 2.0
PATTERNS = {"stripes": (0.0,), "squares": (0.0, 90.0), "hexagons": (0.0, 60.0, 120.0)}
DEFAULT_NX, DEFAULT_NY = 160, 120
# Radius of the round container, in wavelengths of the dominant mode.
DEFAULT_RADIUS_WAVELENGTHS = 4.0
DENSE_DARK = "Greys"     # 0 -> white, 1 -> black: denser is darker
DIVERGING = "RdBu_r"


def pattern_width(K: float) -> float:
    """2 lambda_x = 4 pi / K_x, or LAYER_MODE_WIDTH for the layer mode K_x = 0."""
    if not math.isfinite(K) or K < 0:
        raise InputError(f"the wavenumber must be finite and >= 0, got {K!r}")
    return 4.0 * math.pi / K if K > 0 else LAYER_MODE_WIDTH


def check_field(field: str) -> str:
    if field not in FIELDS:
        raise InputError(f"unknown field {field!r}; choose one of {', '.join(FIELDS)}")
    return field


# ---- vertical patterns on the 2D mesh ----------------------------------------------------
@dataclasses.dataclass
class VerticalPattern:
    """Re{phi_e(Y) exp(i K X)} of one field as a real dolfinx Function on (X, Y)."""

    field: str
    K: float
    omega: complex
    error_estimate: float | None
    width: float
    nx: int
    ny: int
    function: object          # dolfinx.fem.Function (float64, Q1 on the (X, Y) mesh)
    Y: np.ndarray             # heights of the mesh rows
    profile: np.ndarray       # phi_e at Y (complex)

    @property
    def label(self) -> str:
        return LABELS[self.field]

    @property
    def kind(self) -> str:
        return "standing" if self.omega.imag == 0.0 else "travelling"

    def grid(self):
        """(x / width, Y, values) on the structured grid of the mesh vertices: values[j, i]
        at row Y[j] and column x[i]."""
        V = self.function.function_space
        xy = V.tabulate_dof_coordinates()
        ix = np.rint(xy[:, 0] / self.width * self.nx).astype(int)
        iy = np.rint(xy[:, 1] * self.ny).astype(int)
        values = np.empty((self.ny + 1, self.nx + 1))
        values[iy, ix] = self.function.x.array.real
        return np.linspace(0.0, 1.0, self.nx + 1), np.linspace(0.0, 1.0, self.ny + 1), values

    def asymmetry(self) -> float:
        """max |f(x) - f(2 lambda_x - x)| / max |f| over the mesh: 0 for a field symmetric
        about x / 2 lambda_x = 0.5."""
        _, _, f = self.grid()
        scale = float(np.max(np.abs(f)))
        return float(np.max(np.abs(f - f[:, ::-1]))) / scale if scale > 0 else 0.0

    def write_xdmf(self, path) -> Path:
        """The mesh and the field, for ParaView (XDMF + HDF5 side file, both atomic)."""
        return write_xdmf(self, path)


def vertical_pattern(mode, K: float, field: str = "v", nx: int = DEFAULT_NX,
                     ny: int = DEFAULT_NY, error_estimate: float | None = None) -> VerticalPattern:
    """The pattern of `field` of `mode` (a stability.Mode with its eigenvector, computed at
    wavenumber K) on a quadrilateral mesh of nx x ny cells over [0, 2 lambda_x] x [0, 1]."""
    from dolfinx import fem
    from dolfinx import mesh as dmesh
    from mpi4py import MPI

    from . import compat

    check_field(field)
    if mode.vector is None:
        raise SolverError("the pattern needs the eigenvector: compute the mode with vectors=True")
    name = FIELDS[field]
    if name not in mode.problem.fields:
        raise InputError(f"field {field!r} is not part of this (in-plane) eigenproblem")
    K = float(K)
    width = pattern_width(K)
    msh = dmesh.create_rectangle(MPI.COMM_SELF, [np.array([0.0, 0.0]), np.array([width, 1.0])],
                                 [int(nx), int(ny)], cell_type=dmesh.CellType.quadrilateral)
    # Degree 1, like the mesh geometry: what XDMF can store and VTK draws without resampling.
    V = compat.functionspace(msh, compat.element(msh, 1))
    fn = fem.Function(V, dtype=np.float64, name=f"{field}_pattern")
    Y = np.linspace(0.0, 1.0, int(ny) + 1)
    profile = mode.fields(Y)[name]

    def values(x):
        rows = np.clip(np.rint(x[1] * ny).astype(int), 0, ny)
        return np.real(profile[rows] * np.exp(1j * K * x[0]))

    fn.interpolate(values)
    return VerticalPattern(field=field, K=K, omega=complex(mode.omega),
                           error_estimate=error_estimate, width=width, nx=int(nx), ny=int(ny),
                           function=fn, Y=Y, profile=profile)


def write_xdmf(pattern: VerticalPattern, path) -> Path:
    """XDMF refers to its HDF5 file by name: both are written under their final names in
    a temporary directory, then each is moved into place atomically (HDF5 first)."""
    from dolfinx import io as dio
    from mpi4py import MPI

    path = Path(path)
    if path.suffix != ".xdmf":
        raise InputError(f"the XDMF file name must end in .xdmf, got {str(path)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    h5 = path.with_suffix(".h5")
    scratch = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=path.parent))
    try:
        with dio.XDMFFile(MPI.COMM_SELF, str(scratch / path.name), "w") as f:
            f.write_mesh(pattern.function.function_space.mesh)
            f.write_function(pattern.function)
        with atomic_path(h5) as tmp_h5:
            os.replace(scratch / h5.name, tmp_h5)
        with atomic_path(path) as tmp:
            os.replace(scratch / path.name, tmp)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return path


def require_vtx():
    from . import compat

    if not compat.has_adios2():
        raise InputError("--vtx needs dolfinx built with ADIOS2 (io.VTXWriter: Debian 13 and "
                         "later); this dolfinx has none: use --xdmf")


def write_vtx(pattern: VerticalPattern, path) -> Path:
    """The mesh and the field as an ADIOS2 (VTX) directory for ParaView, written under a
    temporary name and renamed into place whole."""
    from dolfinx import io as dio
    from mpi4py import MPI

    require_vtx()
    path = Path(path)
    if path.suffix != ".bp":
        raise InputError(f"the VTX output must end in .bp, got {str(path)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=path.parent))
    try:
        tmp = scratch / path.name
        with dio.VTXWriter(MPI.COMM_SELF, str(tmp), [pattern.function], engine="BP4") as w:
            w.write(0.0)
        if path.is_dir():
            shutil.rmtree(path)
        os.replace(tmp, path)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return path


def profile_cores(Y, phi, threshold: float = 0.1) -> list[tuple[float, float]]:
    """Cores of a pattern along Y: local maxima of |phi_e(Y)| (ends included) above
    `threshold` of the largest, as (Y, signed value of Re phi_e there, rotated so the
    largest is real)."""
    Y, phi = np.asarray(Y), np.asarray(phi)
    mod = np.abs(phi)
    top = float(np.max(mod))
    if top == 0:
        return []
    phase = phi[int(np.argmax(mod))] / top
    rotated = np.real(phi / phase)
    out = []
    n = len(Y)
    for k in range(n):
        left = mod[k - 1] if k > 0 else -np.inf
        right = mod[k + 1] if k < n - 1 else -np.inf
        if mod[k] >= left and mod[k] > right and mod[k] >= threshold * top:
            out.append((float(Y[k]), float(rotated[k])))
    return out


# ---- modes for scenes ------------------------------------------------------------------------
def leading_with_vector(session, Mt, Qt, K, Kz=0.0, cells=None, degree=None, material=None):
    """The leading eigenvalue at (M_t, Q_t, K) (Spectrum.leading's policy) with its
    eigenvector, through the Session's memo (shared by every scene that asks)."""
    from .parameters import Material

    return session.leading(Mt, Qt, K, Kz, material or Material(), vectors=True, cells=cells,
                           degree=degree)


def vertical_panels(session, Mt, Qt, Ks, field="v", nx=DEFAULT_NX, ny=DEFAULT_NY, cells=None,
                    degree=None) -> list[dict]:
    """For each K: the leading eigenvalue (with error estimate) and the pattern of `field`,
    its kind (standing / travelling), asymmetry about x / 2 lambda_x = 0.5 and cores."""
    panels = []
    for K in Ks:
        e = leading_with_vector(session, Mt, Qt, K, cells=cells, degree=degree)
        pat = vertical_pattern(e.mode, K, field, nx=nx, ny=ny, error_estimate=e.error_estimate)
        panels.append({"K": float(K), "eigenvalue": e, "pattern": pat, "kind": pat.kind,
                       "asymmetry": pat.asymmetry(), "cores": profile_cores(pat.Y, pat.profile)})
    return panels


def cores_text(cores) -> str:
    return f"{len(cores)}: " + ", ".join(f"Y = {y:.2f} ({'+' if v > 0 else '-'})" for y, v in cores)


def panel_title(letter: str, panel: dict) -> str:
    e = panel["eigenvalue"]
    return (f"({letter}) $K_x$ = {panel['K']:g}, {panel['kind']}\n"
            f"$\\Omega$ = {e.re:.4f} {e.im:+.4f}i")


def panel_table(panels, letters="abcdef") -> list[str]:
    """Markdown rows: eigenvalue with its error estimate, kind, symmetry and cores."""
    lines = ["| panel | K_x | Re Omega | Im Omega | error est. | kind | asymmetry | cores along Y (sign of v_e) |",
             "|---|---|---|---|---|---|---|---|"]
    for letter, p in zip(letters, panels):
        e = p["eigenvalue"]
        lines.append(f"| ({letter}) | {p['K']:g} | {e.re:.6f} | {e.im:+.6f} | "
                     f"{e.error_estimate:.1e} | {p['kind']} | {p['asymmetry']:.1e} | "
                     f"{cores_text(p['cores'])} |")
    return lines


def profiles_rows(panels) -> list[list]:
    """CSV rows (K, Y, Re phi_e, Im phi_e) of the panels' profiles."""
    return [[p["K"], float(y), float(z.real), float(z.imag)]
            for p in panels for y, z in zip(p["pattern"].Y, p["pattern"].profile)]


# ---- surface patterns -------------------------------------------------------------------
def check_pattern(pattern: str) -> str:
    if pattern not in PATTERNS:
        raise InputError(f"unknown surface pattern {pattern!r}; choose one of "
                         f"{', '.join(PATTERNS)}")
    return pattern


def surface_field(amplitude: complex, K: float, pattern: str, X, Z) -> np.ndarray:
    """Eq 21: Re{v_e(1) sum_j exp(i K (X cos theta_j + Z sin theta_j))}."""
    check_pattern(pattern)
    X, Z = np.asarray(X, dtype=float), np.asarray(Z, dtype=float)
    total = np.zeros(np.broadcast(X, Z).shape, dtype=complex)
    for theta in np.radians(PATTERNS[pattern]):
        total += np.exp(1j * K * (X * math.cos(theta) + Z * math.sin(theta)))
    return np.real(amplitude * total)


@dataclasses.dataclass
class SurfacePattern:
    pattern: str
    K: float
    amplitude: complex        # v_e at the free surface Y = 1
    omega: complex
    error_estimate: float | None
    radius: float

    @property
    def directions(self) -> tuple[float, ...]:
        return PATTERNS[self.pattern]

    def values(self, X, Z) -> np.ndarray:
        """The pattern at (X, Z); NaN outside the container (masked)."""
        out = surface_field(self.amplitude, self.K, self.pattern, X, Z)
        return np.where(np.hypot(X, Z) <= self.radius, out, np.nan)


def rotation_asymmetry(surface: SurfacePattern, degrees: float, samples: int = 201) -> float:
    """max |p(R_theta x) - p(x)| / max |p| over a grid of the inner half of the container
    (rotated points stay inside): 0 if rotating the pattern by `degrees` about the centre
    leaves it unchanged."""
    r = 0.5 * surface.radius
    X, Z = np.meshgrid(np.linspace(-r, r, samples), np.linspace(-r, r, samples))
    inside = np.hypot(X, Z) <= r
    X, Z = X[inside], Z[inside]
    t = math.radians(degrees)
    Xr, Zr = math.cos(t) * X - math.sin(t) * Z, math.sin(t) * X + math.cos(t) * Z
    p = surface_field(surface.amplitude, surface.K, surface.pattern, X, Z)
    q = surface_field(surface.amplitude, surface.K, surface.pattern, Xr, Zr)
    scale = float(np.max(np.abs(p)))
    return float(np.max(np.abs(q - p))) / scale if scale > 0 else 0.0


def surface_pattern(mode, K: float, pattern: str, radius: float | None = None,
                    error_estimate: float | None = None) -> SurfacePattern:
    """The dominant `mode` (with eigenvector, computed at wavenumber K) at the free surface,
    superposed as `pattern` in a container of `radius` (default DEFAULT_RADIUS_WAVELENGTHS
    wavelengths, or LAYER_MODE_WIDTH for K_x = 0)."""
    check_pattern(pattern)
    if mode.vector is None:
        raise SolverError("the surface pattern needs the eigenvector: compute it with vectors=True")
    pattern_width(K)  # rejects a negative or non-finite K
    K = float(K)
    if radius is None:
        radius = DEFAULT_RADIUS_WAVELENGTHS * 2 * math.pi / K if K > 0 else LAYER_MODE_WIDTH
    if not (math.isfinite(radius) and radius > 0):
        raise InputError(f"the container radius must be positive, got {radius!r}")
    amplitude = complex(mode.fields(np.array([1.0]))["nu"][0])
    return SurfacePattern(pattern=pattern, K=K, amplitude=amplitude, omega=complex(mode.omega),
                          error_estimate=error_estimate, radius=float(radius))


# ---- rendering ------------------------------------------------------------------------------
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


def _pixels(bounds, longest=480):
    """Window size with the aspect ratio of the rectangle bounds = (x0, x1, y0, y1)."""
    w, h = bounds[1] - bounds[0], bounds[3] - bounds[2]
    if w >= h:
        return (longest, max(2, int(round(longest * h / w))))
    return (max(2, int(round(longest * w / h))), longest)


def pattern_grid(pattern: VerticalPattern):
    """The pattern's mesh as a pyvista grid in (x / 2 lambda_x, Y), values scaled to
    [-1, 1] by the largest modulus; returns (grid, scale)."""
    pv = _pyvista()
    from . import compat

    cells, types, x = compat.vtk_mesh(pattern.function.function_space)
    x = np.array(x, dtype=float)
    x[:, 0] /= pattern.width
    grid = pv.UnstructuredGrid(cells, types, x)
    f = pattern.function.x.array.real
    scale = float(np.max(np.abs(f)))
    grid.point_data["value"] = f / scale if scale > 0 else f
    return grid, scale


def render_vertical(patterns: list[VerticalPattern], path, titles=None, ncols: int = 3,
                    heading: str | None = None, pixels: int = 420) -> Path:
    """Panels of vertical patterns (x / 2 lambda_x across, Y up) to one PNG: each field
    rendered by pyvista from the mesh function, laid out with axes and one colour bar."""
    import matplotlib.colors as mcolors
    from matplotlib import cm

    from .io import save_figure
    from .plotting import close, figure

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
        image = field_image(grid, colormap(pat.field), bounds, _pixels(bounds, pixels))
        ax.imshow(image, extent=bounds, origin="upper", interpolation="bilinear")
        ax.set_aspect("auto")
        ax.grid(False)
        ax.set_xticks([0.0, 0.5, 1.0])
        ax.set_yticks([0.0, 0.5, 1.0])
        if k % ncols:
            ax.set_yticklabels([])
        ax.set_title(titles[k] if titles else f"$K_x$ = {pat.K:g}", fontsize=9 if n > 1 else 10)
        if k + ncols >= n:  # nothing below: the bottom of its column
            ax.set_xlabel(r"$x / 2\lambda_x$" if pat.K > 0 else f"$X$ / {pat.width:g} (no X dependence)")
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
        bar.set_label(f"{label} / max |{label}|" + ("   (dark = dense)" if field == "v" else ""))
    if heading:
        fig.suptitle(heading, fontsize=11)
    save_figure(fig, path)
    close(fig)
    return path


def render_surface(surface: SurfacePattern, path, title: str | None = None,
                   pixels: int = 560) -> Path:
    """Top view of a surface pattern in its round container to PNG; outside the container
    nothing is drawn (blank)."""
    import matplotlib.colors as mcolors
    from matplotlib import cm

    from .io import save_figure
    from .plotting import close, figure

    pv = _pyvista()
    path = _check_png(path)
    R = surface.radius
    n = int(pixels)
    h = 2 * R / (n - 1)
    grid = pv.ImageData(dimensions=(n, n, 1), spacing=(h, h, 1.0), origin=(-R, -R, 0.0))
    X, Z = grid.points[:, 0], grid.points[:, 1]
    values = surface_field(surface.amplitude, surface.K, surface.pattern, X, Z)
    scale = len(surface.directions) * abs(surface.amplitude)
    grid.point_data["value"] = values / scale if scale > 0 else values
    grid.point_data["r"] = np.hypot(X, Z)
    disc = grid.clip_scalar(scalars="r", value=R, invert=True)
    disc.set_active_scalars("value")
    bounds = (-R, R, -R, R)
    image = field_image(disc, DENSE_DARK, bounds, (pixels, pixels))
    fig, axes = figure(width=5.2, height=4.6, layout="constrained")
    ax = axes[0, 0]
    ax.imshow(image, extent=bounds, origin="upper", interpolation="bilinear")
    t = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(R * np.cos(t), R * np.sin(t), color="k", lw=1.5)
    ax.set_aspect("equal")
    ax.grid(False)
    ax.set_xlabel("$X$")
    ax.set_ylabel("$Z$")
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    mappable = cm.ScalarMappable(norm=mcolors.Normalize(-1.0, 1.0), cmap=DENSE_DARK)
    bar = fig.colorbar(mappable, ax=ax, shrink=0.8, pad=0.03)
    n_modes = len(surface.directions)
    bar.set_label(("p(v') / |v_e(1)|" if n_modes == 1 else f"p(v') / ({n_modes} |v_e(1)|)")
                  + "   (dark = dense)")
    ax.set_title(title or f"{surface.pattern}, K = {surface.K:g}", fontsize=10)
    save_figure(fig, path)
    close(fig)
    return path
