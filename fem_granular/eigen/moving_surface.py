r"""The moving free surface in the eigenproblem: eta as one bordering unknown.

forms.surface writes the surface amplitude eta's kinematics (Omega eta = V(1)) and the terms
the top conditions gain at Y = 1 + eta. eta is one complex number per Fourier mode, and
dolfinx 0.5 has no Real space, so it enters by bordering the assembled matrices:

    A_ext = [[A, c], [d^T, 0]],    B_ext = diag(B, 1),    A_ext q_ext = Omega B_ext q_ext,

with c = -dR/deta (R the perturbation residual plus forms.surface.transfer_terms, c the
vector of that linear form, by ufl.diff with respect to a Constant eta) and d^T q = V(1)
(forms.surface.kinematic_rate), both assembled as vectors. They do not depend on K_x or
K_z, so the polynomial operator A(K) = A0 + K A1 + K^2 A2 stays as it is and is bordered after
it is combined; the Dirichlet rows and columns (V = 0 at the plate) have zero border entries.

K = 0 (and K_z = 0). The column balance Omega (int v' dY + v0(1) eta) = -i K.int v0 u dY
then says int v' + v0(1) eta = 0 for every Omega != 0, and admits one more eigenpair,
Omega = 0: the neighbouring base state of another holdup M_t (its eigenvector is
d(base)/dM_t), which changes the mass and so is no perturbation of a closed layer. At K = 0
the kinematic row is therefore replaced by the mass constraint int v' dY + v0(1) eta = 0
(B row zero): the sum of the continuity rows (the constant is in the solids-fraction space)
with the constraint gives back Omega eta = V(1) up to quadrature, so every Omega != 0 is
kept and the neutral mode is removed instead of left at Omega ~ 0 with a round-off sign.
`mass_constraint=False` keeps the kinematic row at K = 0 (tests compare the two).

Eigenvectors. SLEPc's vectors have n + 1 entries; fem_granular.eigen.problem strips eta from the
mode's Function (the same mixed space as the flat surface, so fields, patterns and the
normalisation see the same layout) and keeps it as Mode.eta, scaled with the vector.
"""

from __future__ import annotations

import weakref

import numpy as np
import scipy.sparse
import ufl
from dolfinx import fem
from petsc4py import PETSc

from forms import coefficients as cf
from forms import surface as surface_forms

from fem_granular.eigen.operators import constant_derivative

SURFACES = ("flat", "moving")
# int |v'| dY below this (eigenvectors have unit L2 norm): the mode has no solids fraction
MIN_MASS = 1e-8


def check_surface(surface) -> str:
    from fem_granular.core import InputError

    if surface not in SURFACES:
        raise InputError(f"surface must be one of {SURFACES}, got {surface!r}")
    return surface


def _vector(form) -> np.ndarray:
    return np.array(fem.assemble_vector(form).array, dtype=complex)


def _csr(M):
    indptr, indices, values = M.getValuesCSR()
    return scipy.sparse.csr_matrix((values, indices, indptr), shape=M.getSize())


def _petsc(S, comm) -> PETSc.Mat:
    S = S.tocsr()
    S.sort_indices()
    return PETSc.Mat().createAIJ(S.shape, csr=(S.indptr.astype(PETSc.IntType),
                                               S.indices.astype(PETSc.IntType),
                                               S.data.astype(PETSc.ScalarType)), comm=comm)


class MovingSurface:
    """The bordering vectors of one StabilityProblem (compiled once; assembled per solve,
    since they follow the base state). `transfer=False` leaves out the transferred top
    terms (c = 0): the fixed-lid eigenvalues plus Omega = 0 (tests); `gradients`: see
    forms.surface ("balance", or "discrete" for the convergence comparison)."""

    def __init__(self, problem, transfer: bool = True, mass_constraint: bool = True,
                 gradients: str = "balance"):
        self.problem = P = problem
        self.transfer, self.mass_constraint = transfer, mass_constraint
        msh = P.space.mesh
        frame, p, C = P.frame, P.params, 1 / P.h
        test = ufl.TestFunction(P.space)
        tests = P.split(test)
        self.eta = fem.Constant(msh, PETSc.ScalarType(1.0))
        R = surface_forms.transfer_terms(frame, p, C, P.v0, P.T0, self.eta, tests, gradients)
        self.c_ufl = cf.compilable(-constant_derivative(R, self.eta))
        self.c_form = fem.form(self.c_ufl)
        # d^T q = V(1), m^T q = int v' dY: the basis is real, so the conjugate test function
        # (which complex UFL requires of a linear form) gives the same entries.
        u, nu, _ = P.split(ufl.conj(test))
        self.d_form = fem.form(surface_forms.kinematic_rate(frame, u))
        self.m_ufl = cf.compilable(surface_forms.column_mass(frame, nu))
        self.v0_ufl = cf.compilable(P.v0 * frame.ds_top)
        self.m_form, self.v0_top = fem.form(self.m_ufl), fem.form(self.v0_ufl)
        iV = P.fields.index("V")
        self.bc_dofs = np.asarray(_bc_dofs(P, iV), dtype=np.int64)
        self.comm = msh.comm
        self.A = self.B = None
        self._key = self._B_key = self._A_pattern = None
        self._vecs = None

    def at_rest(self) -> bool:
        """K = K_z = 0: the mass constraint replaces the kinematic row (module docstring)."""
        K, Kz = (complex(np.ravel(k.value)[0]) for k in self.problem.wavenumbers)
        return self.mass_constraint and K == 0 and Kz == 0

    def vectors(self):
        """(c, d, m, v0(1)) at the current base state; zero in the Dirichlet entries."""
        n = self.problem.space.dofmap.index_map.size_local * self.problem.space.dofmap.index_map_bs
        c = _vector(self.c_form)[:n] if self.transfer else np.zeros(n, complex)
        d, m = _vector(self.d_form)[:n], _vector(self.m_form)[:n]
        for vec in (c, d, m):
            vec[self.bc_dofs] = 0.0
        return c, d, m, complex(fem.assemble_scalar(self.v0_top))

    def _fingerprint(self) -> np.ndarray:
        """The values c, d, m, v0(1) and B depend on (base state and parameters)."""
        P = self.problem
        deps = [P.base_fn, P.h, P.Mt, *(getattr(P.params, f) for f in P.params.__dict__
                                        if hasattr(getattr(P.params, f), "value"))]
        return np.concatenate([np.ravel(np.asarray(d.x.array if hasattr(d, "x") else d.value,
                                                   dtype=complex)) for d in deps])

    def extend(self, A, B):
        """(A_ext, B_ext) for the matrices A(K), B just assembled. The vectors (and B_ext)
        are assembled again only when the base state or a parameter changed; A_ext keeps
        its PETSc matrix while its sparsity does, and only its values are set."""
        key = self._fingerprint()
        rest = self.at_rest()
        if self._key is None or key.shape != self._key.shape or not np.array_equal(key, self._key):
            self._vecs, self._key, self._B_key = self.vectors(), key, None
        c, d, m, v0 = self._vecs
        last, corner, b_corner = (m, v0, 0.0) if rest else (d, 0.0, 1.0)
        n = c.size
        indptr, indices, data = A.getValuesCSR()
        rows = np.flatnonzero(c)
        at = indptr[rows + 1]                    # the end of each row: column n comes last
        cols_last = np.flatnonzero(last)
        new_indptr = np.concatenate([indptr + np.searchsorted(rows, np.arange(n + 1), "left"),
                                     [0]]).astype(PETSc.IntType)
        new_indices = np.concatenate([np.insert(indices, at, n), cols_last, [n]])
        new_data = np.concatenate([np.insert(data, at, c[rows]), last[cols_last], [corner]])
        new_indptr[-1] = new_indices.size
        new_indices = new_indices.astype(PETSc.IntType)
        new_data = new_data.astype(PETSc.ScalarType)
        same = (self.A is not None and self._A_pattern is not None
                and np.array_equal(self._A_pattern[0], new_indptr)
                and np.array_equal(self._A_pattern[1], new_indices))
        if same:
            self.A.setValuesCSR(new_indptr, new_indices, new_data)
            self.A.assemble()
        else:
            self.A = PETSc.Mat().createAIJ((n + 1, n + 1), csr=(new_indptr, new_indices, new_data),
                                           comm=self.comm)
            self._A_pattern = (new_indptr, new_indices)
        if self._B_key != (rest,) or self.B is None:
            B_ext = scipy.sparse.block_diag([_csr(B), scipy.sparse.csr_matrix([[b_corner]])],
                                            format="csr")
            self.B, self._B_key = _petsc(B_ext, self.comm), (rest,)
        return self.A, self.B

    @staticmethod
    def eta_of(raw: np.ndarray, fn: fem.Function) -> complex:
        """eta of the raw SLEPc vector `raw`, scaled as its field part was into `fn`."""
        n = fn.x.array.size
        k = int(np.argmax(np.abs(raw[:n])))
        return complex(raw[n] * fn.x.array[k] / raw[k])


def _bc_dofs(problem, iV):
    from fem_granular.core.meshes import PLATE

    imesh = problem.base_solver.imesh
    plate = imesh.facet_tags.find(PLATE)
    V = problem.space.sub(iV)
    return fem.locate_dofs_topological(V, 0, plate)


# ---- the column mass balance of any mode (flat or moving) -------------------------------------
class _MassForms:
    def __init__(self, problem):
        P = problem
        self.q = fem.Function(P.space)
        u, nu, _ = P.split(self.q)
        frame = P.frame
        self.mass = fem.form(cf.compilable(surface_forms.column_mass(frame, nu)))
        self.mass_abs = fem.form(cf.compilable(surface_forms.column_mass(frame, abs(nu))))
        self.flux = fem.form(cf.compilable(surface_forms.horizontal_mass_flux(frame, P.v0, u)))
        self.V_top = fem.form(surface_forms.kinematic_rate(frame, u))
        self.v0_top = fem.form(cf.compilable(P.v0 * frame.ds_top))
        # int v0 |U| dY and int v0 |W| dY: the sizes of the horizontal terms
        self.U_abs = fem.form(cf.compilable(surface_forms.column_mass(frame, P.v0 * abs(u[0]))))
        self.W_abs = (fem.form(cf.compilable(surface_forms.column_mass(frame, P.v0 * abs(u[2]))))
                      if "W" in P.fields else None)


_MASS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def mass_balance(mode, K: float, Kz: float = 0.0) -> dict:
    """The column mass balance of an eigenpair at wavenumbers (K, Kz). Its terms are

        D = Omega int v' dY + Omega v0(1) eta + i (K int v0 U dY + K_z int v0 W dY),

    the rate of change of the column's mass and its horizontal divergence (eta = 0 for the
    flat surface). A mass-conserving mode has D = 0; the flat surface has D = -v0(1) V(1),
    the mass carried through the lid. "residual" is |D| over the sum of the terms' moduli
    (|Omega| int |v'| + |Omega| v0(1) |eta| + |K| int v0 |U| + |K_z| int v0 |W|), between 0
    (conserved) and 1 (nothing balances the lid's flux): at K = 0 it is
    |int v' + v0(1) eta| / (int |v'| + v0(1) |eta|), which is 1 for a flat mode whose v'
    has one sign. None when the mode has no solids fraction (the U, W shear modes at K =
    0) or all terms vanish. Also returned: the integrals, v0(1), V(1), eta."""
    P = mode.problem
    if mode.vector is None:
        from fem_granular.core import SolverError

        raise SolverError("the mass balance needs the mode's eigenvector")
    if P not in _MASS:
        _MASS[P] = _MassForms(P)
    f = _MASS[P]
    P.K.value, P.Kz.value = K, Kz        # the mode's wavenumbers (the flux form's i K)
    f.q.x.array[:] = mode.vector.x.array

    def integral(form):
        return complex(fem.assemble_scalar(form)) if form is not None else 0j

    mass, flux, V_top = integral(f.mass), integral(f.flux), integral(f.V_top)
    mass_abs = abs(integral(f.mass_abs))
    v0 = float(np.real(integral(f.v0_top)))
    eta = complex(mode.eta) if getattr(mode, "eta", None) is not None else 0j
    omega = complex(mode.omega)
    defect = omega * (mass + v0 * eta) + flux
    size = (abs(omega) * (mass_abs + v0 * abs(eta)) + abs(K) * abs(integral(f.U_abs))
            + abs(Kz) * abs(integral(f.W_abs)))
    residual = None
    # v' = 0 (the U and W shear modes at K = 0): no column mass to balance
    if mass_abs > MIN_MASS and size > 0:
        residual = abs(defect) / size
    return {"mass": mass, "mass_abs": mass_abs, "v0_top": v0, "V_top": V_top, "eta": eta,
            "horizontal_flux": flux, "defect": defect, "residual": residual}


def leading_mode(spectrum, lead, K: float, Kz: float, nev: int):
    """The Mode (with eigenvector) of a Spectrum's leading Eigenvalue `lead`: solved again
    with vectors on the mesh it was resolved on, at its target, the nearest eigenvalue."""
    if lead.mode is not None and lead.mode.vector is not None:
        return lead.mode
    while spectrum.cells != lead.cells:
        spectrum = spectrum.refined()
    modes = spectrum.fine.solve(K, Kz, nev=nev, target=lead.target, vectors=True)
    return min(modes, key=lambda m: abs(m.omega - lead.omega))


def leading_mass_record(spectrum, lead, K: float, Kz: float, nev: int) -> dict:
    """The JSON keys of `eig` for the leading eigenpair: with the moving surface "eta" ({re,
    im}) and "mass_residual" (mass_balance's residual), with the flat one
    "mass_flux_defect" (the same quantity, eta = 0). None when it is undefined."""
    mode = leading_mode(spectrum, lead, K, Kz, nev)
    balance = mass_balance(mode, K, Kz)
    if spectrum.surface == "moving":
        return {"eta": {"re": balance["eta"].real, "im": balance["eta"].imag},
                "mass_residual": balance["residual"]}
    return {"mass_flux_defect": balance["residual"]}
