"""UFL algebra on the eigenproblem's forms: derivatives by a Constant, the polynomial in
the wavenumbers, and the linearisation of a residual (no dolfinx objects: forms in, forms out)."""

from __future__ import annotations

import math

import numpy as np
import ufl
from ufl.algorithms.apply_algebra_lowering import apply_algebra_lowering
from ufl.algorithms.apply_derivatives import apply_derivatives
from ufl.algorithms.map_integrands import map_integrands

from forms import coefficients as cf


def constant_derivative(form, c):
    """d form / d c for a fem.Constant c (scalar), by ufl.diff with respect to a
    ufl.variable put in its place. A real parameter: conj(c) differentiates to 1 too."""
    var = ufl.variable(c)
    replaced = ufl.replace(form, {c: var})
    return apply_derivatives(apply_algebra_lowering(
        map_integrands(lambda e: ufl.diff(e, var), replaced)))


def wavenumber_terms(form, variables, degree: int = 2):
    """[(A_e, e)] with form = sum_e prod x^e A_e for the Constants `variables` x, of total
    degree <= `degree`, the constant term first (empty terms left out); None if the form
    is not such a polynomial (a derivative of order degree + 1 does not vanish)."""
    zero = {x: ufl.as_ufl(0.0) for x in variables}
    n = len(variables)
    # Each derivative from the one of one order lower (memoised): symbolic differentiation
    # of the full form is the costly part of building a problem.
    derivatives = {(0,) * n: form}

    def derivative(e):
        if e not in derivatives:
            i = next(j for j, k in enumerate(e) if k > 0)
            lower = derivative(e[:i] + (e[i] - 1,) + e[i + 1:])
            derivatives[e] = lower if lower.empty() else constant_derivative(lower, variables[i])
        return derivatives[e]

    if any(not derivative(e).empty() for e in _exponents(n, degree + 1)):
        return None
    terms = []
    for e in (e for total in range(degree + 1) for e in _exponents(n, total)):
        d = derivative(e)
        if d.empty():
            if not any(e):
                return None
            continue
        scale = 1.0 / float(np.prod([math.factorial(k) for k in e]))
        d = ufl.replace(d, zero)
        if d.empty():
            continue
        terms.append((cf.compilable(scale * d if scale != 1.0 else d), e))
    if not terms or any(terms[0][1]):
        return None
    return terms


def _exponents(n: int, total: int):
    """All n-tuples of non-negative integers summing to `total`."""
    if n == 1:
        yield (total,)
        return
    for k in range(total, -1, -1):
        for rest in _exponents(n - 1, total - k):
            yield (k, *rest)


def linearised_forms(R, q, q_t, trial, nfields):
    """(A, B) = (-dR/dq, dR/dq_t) at q = q_t = 0 for a residual R of the perturbation
    function q and its rate q_t; q and q_t are then replaced by zero, so the compiled kernels
    do not carry them."""
    zero = ufl.as_vector([0.0] * nfields)

    def linearise(f):
        form = apply_derivatives(apply_algebra_lowering(ufl.derivative(R, f, trial)))
        return ufl.replace(form, {q: zero, q_t: zero})

    return -linearise(q), linearise(q_t)
