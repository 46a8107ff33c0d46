"""The top condition (forms.constitutive.TOP_CONDITIONS, CLI --top) as the solvers see it:
which names exist, which empty the surface (v(1) = 0: fem_granular.base.solver then uses the
shifted-logit unknown, fem_granular.base.state the atmosphere's height map), and where the linear
stability problem is defined (not for an emptying top)."""

from forms import constitutive as law

from fem_granular.core import InputError


def check_top(top) -> str:
    """`top` if it names a top condition of forms.constitutive.TOP_CONDITIONS."""
    if not isinstance(top, str) or top not in law.TOP_CONDITIONS:
        raise InputError(f"top must be one of {', '.join(law.TOP_CONDITIONS)}, got {top!r}")
    return top


def empties(top: str) -> bool:
    """True if the top condition forces v(1) = 0 (the shifted-logit unknown is used)."""
    return top in law.EMPTYING_TOPS


def check_stability_top(top) -> str:
    """`top` if the linear stability problem is defined for it: not for an emptying top,
    whose layer has no top (H infinite) while the eigenproblem scales lengths by H and
    holds its top conditions at the flat surface Y = 1 (forms.perturbation)."""
    if empties(check_top(top)):
        raise InputError(f"--top {top} has no linear stability problem: zero normal stress "
                         "empties the surface, so the layer is an atmosphere without a top "
                         "(H/d_p infinite), while the linear theory scales lengths by H and "
                         "holds its top conditions at the flat surface Y = 1; use --top "
                         f"force-balance (`fem-granular base --top {top}` solves its base state)")
    return top
