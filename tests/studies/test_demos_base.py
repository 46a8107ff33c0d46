"""The base-state demos (figures 3-6, tables 3-4) on small inputs: physical and numerical
properties of what their compute() functions return, and one scene end to end."""

import csv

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


@pytest.mark.regression
@pytest.mark.paper
def test_fig03_density_maximum_in_upper_bed_rising_with_energy_input(session):
    demo = load_demo("fig03_04_profiles")
    data = demo.compute(Qt_values=(23.32, 46.65, 69.97), Mt_values=(2.75, 4.75),
                        Y=Y_COARSE, session=session, **SMALL)
    assert len(data["a"]) == 3 and len(data["b"]) == 2   # one curve per Q_t, per M_t
    Yc_a = [c["Yc"] for c in data["a"]]
    assert all(0.5 < c["Yc"] < 1.0 for c in data["a"] + data["b"])
    assert np.all(np.diff(Yc_a) > 0)
    for c in data["a"] + data["b"]:
        assert c["v_max"] >= np.max(c["v"]) - 1e-12      # the located maximum is one
        assert c["v"][0] < c["v_max"] and c["v"][-1] < c["v_max"]


@pytest.mark.consistency
def test_fig05_flux_decays_to_zero_and_elastic_plate_transfers_more(session):
    demo = load_demo("fig05_energy_flux")
    data = demo.compute(Qt_b_values=(46.65, 81.63), Mt_c_values=(2.75, 5.5), Y=Y_COARSE,
                        session=session, **SMALL)
    curves = [c for _, c in demo.curves(data)]
    assert len(curves) == 6
    for c in curves:
        assert np.all(np.diff(c["flux"]) < 0)
        assert abs(c["flux"][-1]) < 1e-9 * c["Qt"]
        assert 0.0 < c["flux"][0] < c["Qt"]
        # measured: 1.1e-16 (was rel=1e-10), imbalance 1.0e-10 (was 1e-8)
        assert c["flux"][0] == pytest.approx(c["Qt"] * c["transferred"], rel=1e-14)
        assert abs(c["imbalance"]) < 1e-9  # quadrature of the weak form vs 12-point Gauss
    by_ew = {c["e_w"]: c["transferred"] for c in data["a"]}
    assert by_ew[0.97] > by_ew[0.5]


@pytest.mark.consistency
def test_fig06_returns_differences_and_height_matching_makes_beds_identical(session):
    demo = load_demo("fig06_source_sink")
    data = demo.compute(Y=Y_COARSE, session=session, **SMALL)
    paper, matched = data["paper_pair"], data["matched_pair"]
    for diff in (paper, matched):
        assert set(diff) == {"dv", "dT_rel", "dH_rel"}
        assert all(np.isfinite(x) and x >= 0 for x in diff.values())
    assert paper["dv"] > 1e-3 and paper["dT_rel"] > 1e-2      # the paper's pair differs
    # e_w enters only the plate condition: the same H is the same bed.
    assert matched["dH_rel"] < 1e-9
    assert matched["dv"] < 1e-7 and matched["dT_rel"] < 1e-6
    assert 0.0 < data["matched"]["Qt"] < data["sink"]["Qt"]

@pytest.mark.contract
def test_scene_writes_its_files(tmp_path, session):
    text = load_demo("fig03_04_profiles").scene(tmp_path, session, quick=True)
    assert text.startswith("## Figures 3 and 4") and "nan" not in text.lower()
    for png in ("fig03_solids_fraction.png", "fig04_temperature.png"):
        data = (tmp_path / png).read_bytes()
        assert len(data) > 10_000 and data[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("fig03_04_profiles.csv", "fig03_maxima.csv"):
        with open(tmp_path / name) as f:
            rows = list(csv.reader(f))
        assert len(rows) > 5 and all(len(r) == len(rows[0]) for r in rows)
    assert not list(tmp_path.glob(".*"))            # no temporary files left behind
