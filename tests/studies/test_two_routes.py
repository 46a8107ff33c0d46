"""The two routes to the moving-surface eigenvalues at K_x > 0 (fem_granular.studies.two_routes)
at a cheap resolution: the box's linearisation (no Fourier ansatz, no boundary transfer)
approaches the Fourier route's eigenvalue as the box is refined in X, at a rate."""

import pytest

from fem_granular.core import Resolution
from fem_granular.studies import two_routes


@pytest.mark.consistency
@pytest.mark.parametrize("point", [("A", 3.0, 19.83, 0.5), ("C", 3.0, 51.31, 2.5)],
                         ids=["A-complex-pair", "C-stationary"])
@pytest.mark.slow
def test_the_box_approaches_the_fourier_eigenvalue(point):
    r = two_routes.compare_point(*point, nx_values=(4, 8), resolution=Resolution(12, 3, 3.0),
                                 nev=1)
    coarse, fine = (row["differences"][0] for row in r["rows"])
    assert fine < 1e-4 and coarse / fine > 8.0      # X error falls (rate > 3) to 1e-4


@pytest.mark.contract
def test_verdicts_hold_only_below_the_agreement():
    w = complex(-0.1, 0.3)
    pt = {"name": "A", "Mt": 3.0, "Qt": 19.83, "K": 0.5,
          "fourier": [{"omega": w, "error_estimate": 1e-9}],
          "rows": [{"nx": 8, "differences": [1e-5]}, {"nx": 16, "differences": [5e-7]}],
          "rates": [[4.3]]}
    assert [v.holds for v in two_routes.verdicts({"points": [pt]})] == [True]
    pt["rows"][-1]["differences"] = [2e-6]
    assert [v.holds for v in two_routes.verdicts({"points": [pt]})] == [False]
