"""Files of `fem-granular evolve`: history, XDMF/VTX time series, images, GIF.

Every file is written under a temporary name and renamed into place (fem_granular.core.files).
The stored profiles (frames) are on PROFILE_POINTS uniform mass coordinates; the time
series are written on a P1 interval mesh whose nodes are exactly those points, with the
fields V, v, T* and the height Y of each material point (units of the base height), so a
viewer can plot any of them against Y.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem_granular.core import files

FIELDS = ("Y", "V", "v", "T")


def write_history(path, header, rows):
    return files.write_csv(path, header, rows)


def _series_functions(points: int):
    from dolfinx import fem
    from dolfinx import mesh as dmesh
    from mpi4py import MPI

    from fem_granular.core import compat

    msh = dmesh.create_interval(MPI.COMM_SELF, points - 1, [0.0, 1.0])
    space = compat.functionspace(msh, compat.element(msh, 1))
    s = space.tabulate_dof_coordinates()[:, 0]
    order = np.rint(s * (points - 1)).astype(int)
    fns = [fem.Function(space, name=name) for name in FIELDS]
    return msh, fns, order


def write_xdmf(path: Path, frames) -> Path:
    """Frames as an XDMF time series (mesh of the mass coordinate, P1)."""
    from dolfinx import io as dio
    from mpi4py import MPI

    path = Path(path)
    msh, fns, order = _series_functions(frames[0][1].size)
    with files.atomic_xdmf(path) as tmp:
        with dio.XDMFFile(MPI.COMM_SELF, str(tmp), "w") as f:
            f.write_mesh(msh)
            for t, *fields in frames:
                for fn, values in zip(fns, fields):
                    fn.x.array[:] = values[order]
                    f.write_function(fn, float(t))
    return path


def write_vtx(path: Path, frames) -> Path | None:
    """The same series as an ADIOS2 (VTX) directory where dolfinx has ADIOS2, else None."""
    from fem_granular.core import compat

    if not compat.has_adios2():
        return None
    from dolfinx import io as dio
    from mpi4py import MPI

    path = Path(path)
    _, fns, order = _series_functions(frames[0][1].size)
    with files.atomic_directory(path) as tmp:
        with dio.VTXWriter(MPI.COMM_SELF, str(tmp), fns, engine="BP4") as w:
            for t, *fields in frames:
                for fn, values in zip(fns, fields):
                    fn.x.array[:] = values[order]
                w.write(float(t))
    return path


def _grids(frames):
    t = np.array([f[0] for f in frames])
    Y = np.array([f[1] for f in frames])
    return t, Y, {"V": np.array([f[2] for f in frames]), "v": np.array([f[3] for f in frames]),
                  "T": np.array([f[4] for f in frames])}


def space_time(path: Path, frames, base, norms, title: str = "") -> Path:
    """v(Y, t) and T*(Y, t) as colour maps over the moving layer (each material point at its
    height), and below them the departure from the base state `base` (Y, V, v, T on the same
    mass coordinates) divided by the perturbation norm at that time (`norms`, one per
    frame), so that the shape of a decaying or growing perturbation stays visible."""
    from fem_granular.core.plotting import close, figure

    t, Y, f = _grids(frames)
    tt = np.repeat(t[:, None], Y.shape[1], axis=1)
    fig, axes = figure(ncols=2, nrows=2, width=5.0, height=3.4)
    scale = np.where(np.asarray(norms) > 0, np.asarray(norms), 1.0)[:, None]
    for col, (name, label, k) in enumerate((("v", "v", 2), ("T", "T*", 3))):
        ax = axes[0, col]
        ax.grid(False)
        m = ax.pcolormesh(tt, Y, f[name], shading="gouraud", cmap="viridis")
        fig.colorbar(m, ax=ax, label=label)
        ax.set_title(f"{label}(Y, t)")
        rel = (f[name] - base[k][None, :]) / base[k][None, :] / scale
        lim = float(np.max(np.abs(rel))) or 1.0
        ax = axes[1, col]
        ax.grid(False)
        m = ax.pcolormesh(tt, Y, rel, shading="gouraud", cmap="RdBu_r", vmin=-lim, vmax=lim)
        fig.colorbar(m, ax=ax, label=f"({label} - base) / base / norm", format="%.2g")
        ax.set_title(f"departure of {label} over the perturbation norm")
        for a in axes[:, col]:
            a.set_xlabel("t  (units of (H/g)^(1/2))")
            a.set_ylabel("Y  (units of base height H)")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    files.save_figure(fig, path)
    close(fig)
    return Path(path)


def growth_curve(path: Path, t, norm, omega_re: float, fit: dict, title: str = "") -> Path:
    """Perturbation norm against time with the eigenvalue's slope and the fitted one."""
    from fem_granular.core.plotting import close, figure

    fig, axes = figure(width=6.0, height=4.0)
    ax = axes[0, 0]
    t, norm = np.asarray(t), np.asarray(norm)
    good = norm > 0
    ax.semilogy(t[good], norm[good], color="C0", label="perturbation norm (evolution)")
    if norm[0] > 0:
        tl = np.linspace(t[0], t[-1], 50)
        line = norm[0] * np.exp(omega_re * (tl - t[0]))
        keep = line > 1e-3 * norm[good].min()
        ax.semilogy(tl[keep], line[keep], "k--", lw=1.0,
                    label=f"eigenvalue slope Re Omega = {omega_re:.6g}")
    if fit.get("rate") is not None:
        ax.axvspan(*fit["window"], color="C1", alpha=0.12,
                   label=f"fit window: rate {fit['rate']:.6g} ({fit['method']})")
    ax.set_xlabel("t  (units of (H/g)^(1/2))")
    ax.set_ylabel("norm of (logit v, log T*) departure")
    ax.legend(loc="best")
    if title:
        ax.set_title(title)
    files.save_figure(fig, path)
    close(fig)
    return Path(path)


def profiles_gif(path: Path, frames, count: int = 60) -> str | None:
    """An animation of v(Y) and T*(Y); None if pillow is missing (the reason is returned
    to the caller by `gif_missing`)."""
    import importlib.util

    if importlib.util.find_spec("PIL") is None:
        return None
    from matplotlib.animation import PillowWriter

    from fem_granular.core.plotting import close, figure

    t, Y, f = _grids(frames)
    pick = np.unique(np.linspace(0, t.size - 1, min(count, t.size)).astype(int))
    fig, axes = figure(ncols=2, width=3.6, height=3.6)
    ax_v, ax_T = axes[0]
    (lv,) = ax_v.plot(f["v"][0], Y[0], color="C0")
    ax_v.plot(f["v"][0], Y[0], color="0.6", lw=0.8, ls="--", label="t = 0")
    (lT,) = ax_T.semilogx(f["T"][0], Y[0], color="C3")
    ax_T.semilogx(f["T"][0], Y[0], color="0.6", lw=0.8, ls="--")
    ax_v.set_xlim(0, 1.05 * f["v"].max())
    ax_T.set_xlim(0.8 * f["T"].min(), 1.25 * f["T"].max())
    for ax, lab in ((ax_v, "v"), (ax_T, "T*")):
        ax.set_ylim(0, 1.05 * Y.max())
        ax.set_xlabel(lab)
        ax.set_ylabel("Y")
    ax_v.legend(loc="upper right")
    stamp = fig.suptitle("")
    writer = PillowWriter(fps=10)
    with files.atomic_path(path) as tmp:
        with writer.saving(fig, str(tmp), dpi=80):
            for k in pick:
                lv.set_data(f["v"][k], Y[k])
                lT.set_data(f["T"][k], Y[k])
                stamp.set_text(f"t = {t[k]:.4g}")
                writer.grab_frame()
    close(fig)
    return str(path)
