"""The base-state demos (figures 3-6, tables 3-4) on small inputs: physical and numerical
properties of what their compute() functions return, and one scene end to end."""

import numpy as np
import pytest

from fem_granular.studies.report import load_demo
from fem_granular.studies import Session

Y_COARSE = np.linspace(0.0, 1.0, 21)
SMALL = {"cells": 16, "degree": 2}
PAPER_H_A = 0.43137e-2


@pytest.fixture(scope="module")
def session():
    return Session()


@pytest.fixture(scope="module")
def resolution_study():
    demo = load_demo("table03_04_base_resolution")
    return demo.compute(points={"A": (3.0, 19.83)}, degrees=(1, 2), cells=(10, 20, 40),
                        extra_cells={}, reference=(3, 80), repeats=1)


@pytest.mark.consistency
def test_table_convergence_orders_of_H(resolution_study):
    rates = resolution_study["points"]["A"]["rates"]
    assert 1.8 < rates[1]["H"] < 2.3, rates
    assert 3.5 < rates[2]["H"] < 4.6, rates
    assert rates[1]["profile"] > 1.3 and rates[2]["profile"] > 2.3, rates


@pytest.mark.regression
@pytest.mark.paper
def test_table_point_A_height_matches_paper(resolution_study):
    H_cm = resolution_study["points"]["A"]["reference"]["H_cm"]
    assert H_cm * 1e-2 == pytest.approx(PAPER_H_A, rel=3e-3)

