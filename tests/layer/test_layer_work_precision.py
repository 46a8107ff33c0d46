"""The (X, Y) layer's work-precision study on a tiny box: the adaptive step's error follows its
tolerance, and the Richardson reference is better than every run it judges (consistency: any
physics)."""

import pytest

from fem_granular.core import Resolution
from fem_granular.studies import layer_work_precision as study


@pytest.mark.consistency
@pytest.mark.parametrize("point", [(3.0, 50.0), (4.75, 120.0)])
def test_error_follows_the_tolerance(point):
    tols = (1e-3, 1e-4, 1e-5)
    d = study.measure(*point, resolution=Resolution(6, 2, 3.0), nx=4, tolerances=tols,
                      t_end=0.5, n_ref=20)
    errs = [r["error"] for r in d["rows"]]
    assert all(b < a for a, b in zip(errs, errs[1:])), errs
    # the step controller holds the local error near the tolerance; over a short run the
    # global error stays within a small multiple of it
    assert all(e < 10 * tol for e, tol in zip(errs, tols)), errs
    assert d["reference_error"] < min(errs)
    assert all(r["steps"] > 0 and r["runtime_s"] > 0 for r in d["rows"])
    names = [v.claim for v in study.verdicts(d)]
    assert all(v.holds for v in study.verdicts(d)), names
