"""Patterns of the perturbations (paper sections 5 and 6): on a 2D (X, Y) mesh, and at the surface.

Vertical patterns. A mode q'(X, Y) = Re{phi_e(Y) exp(i K_x X)} of one field (v', V', T'
or U') is carried as a dolfinx Function on a quadrilateral mesh of [0, 2 lambda_x] x [0, 1]
in (X, physical height Y), lambda_x = 2 pi / K_x, interpolated at the mesh's dof
coordinates from the 1D eigenvector (Mode.fields at their Y). The eigenvectors are
normalised reproducibly (unit L2 norm, v' real and positive where its modulus is largest),
so a standing wave, whose phi_e is real, gives v' = v_e(Y) cos(K_x X): symmetric about
x / 2 lambda_x = 0.5; a travelling wave's phase varies with Y and is not. For K_x = 0 (the
layer mode) there is no X dependence and no wavelength: the mesh gets the fixed width
LAYER_MODE_WIDTH. Patterns are written as XDMF (+ HDF5) for ParaView, and as VTX (ADIOS2)
where dolfinx has it.

Surface patterns (eq 21). The dominant mode superposed in one, two or three directions,
p(v') = Re{v_e(1) sum_j exp(i K (X cos theta_j + Z sin theta_j))}, theta_j = 0 (stripes),
0 and 90 degrees (squares), 0, 60 and 120 degrees (hexagons), seen from above in a round
container: only the disc of radius `radius` carries values.

Rendering (off-screen, pyvista + matplotlib) is fem_granular.patterns.rendering; its functions are
re-exported here.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from fem_granular.core import InputError, SolverError
from fem_granular.core.files import atomic_directory, atomic_xdmf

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
HEIGHT_LIGHT = "Greys_r"  # 0 -> black, 1 -> white: a moving surface's crests are light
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
    # the mode's surface displacement (moving surface: the top at Y = 1 + Re{eta exp(iKX)}
    # in the eigenvector's normalisation); None with the flat surface
    eta: complex | None = None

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
                     ny: int = DEFAULT_NY, error_estimate: float | None = None,
                     width: float | None = None) -> VerticalPattern:
    """The pattern of `field` of `mode` (a stability.Mode with its eigenvector, computed at
    wavenumber K) on a quadrilateral mesh of nx x ny cells over [0, 2 lambda_x] x [0, 1],
    or over [0, width] x [0, 1] (a common X extent for modes of different wavelengths; then
    `asymmetry` is not about the middle of two wavelengths and means nothing)."""
    from dolfinx import fem
    from dolfinx import mesh as dmesh
    from mpi4py import MPI

    from fem_granular.core import compat

    check_field(field)
    if mode.vector is None:
        raise SolverError("the pattern needs the eigenvector: compute the mode with vectors=True")
    name = FIELDS[field]
    if name not in mode.problem.fields:
        raise InputError(f"field {field!r} is not part of this (in-plane) eigenproblem")
    K = float(K)
    own = pattern_width(K)   # also rejects a negative or non-finite K
    width = own if width is None else float(width)
    if not (math.isfinite(width) and width > 0):
        raise InputError(f"the pattern width must be positive, got {width!r}")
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
                           function=fn, Y=Y, profile=profile,
                           eta=None if getattr(mode, "eta", None) is None else complex(mode.eta))


def write_xdmf(pattern: VerticalPattern, path) -> Path:
    """The mesh and the field as XDMF + HDF5 side file (`path` with .h5), both written
    whole or not at all (io.atomic_xdmf)."""
    from dolfinx import io as dio
    from mpi4py import MPI

    with atomic_xdmf(path) as tmp:
        with dio.XDMFFile(MPI.COMM_SELF, str(tmp), "w") as f:
            f.write_mesh(pattern.function.function_space.mesh)
            f.write_function(pattern.function)
    return Path(path)


def require_vtx():
    from fem_granular.core import compat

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
    with atomic_directory(path) as tmp:
        with dio.VTXWriter(MPI.COMM_SELF, str(tmp), [pattern.function], engine="BP4") as w:
            w.write(0.0)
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
    from fem_granular.core import Material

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
    # the surface displacement of a moving surface's mode (None for the flat surface): then
    # the pattern drawn is the height of the surface, p(eta), not p(v')
    eta: complex | None = None

    @property
    def directions(self) -> tuple[float, ...]:
        return PATTERNS[self.pattern]

    @property
    def drawn(self) -> str:
        """What the pattern shows: "eta" (the moving surface's height) or "v" (v' at Y = 1)."""
        return "v" if self.eta is None else "eta"

    @property
    def drawn_amplitude(self) -> complex:
        return self.amplitude if self.eta is None else self.eta

    def values(self, X, Z) -> np.ndarray:
        """The pattern at (X, Z); NaN outside the container (masked)."""
        out = surface_field(self.drawn_amplitude, self.K, self.pattern, X, Z)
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
    wavelengths, or LAYER_MODE_WIDTH for K_x = 0): v' at Y = 1, and for a moving surface
    also its displacement eta, which is then the pattern drawn (the surface's height)."""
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
    eta = getattr(mode, "eta", None)
    return SurfacePattern(pattern=pattern, K=K, amplitude=amplitude, omega=complex(mode.omega),
                          error_estimate=error_estimate, radius=float(radius),
                          eta=None if eta is None else complex(eta))
