"""Contracts of `fem-granular wnl`: the JSON keys of the issue, one-line errors, no NaN."""

import json
import math

import pytest

from fem_granular.cli.main import main

pytestmark = pytest.mark.contract

KEYS = {"Mt", "Qt_c", "K_c", "sigma1", "landau_stripes", "quadratic_hexagons", "cross_coupling",
        "prediction", "amplitude_slope", "convergence"}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_json_contract(capsys):
    code, out, _ = run(capsys, "wnl", "--Mt", "3", "--Qt-range", "44:46", "--Qt-step", "1",
                       "--theta", "45,90", "--json")
    assert code == 0
    rec = json.loads(out)
    assert KEYS <= set(rec)
    assert [th for th, _ in rec["cross_coupling"]] == [45.0, 90.0, 120.0]
    conv = rec["convergence"]
    for key in ("sigma1", "landau_stripes", "quadratic_hexagons", "amplitude_slope"):
        assert math.isfinite(conv[key]) and conv[key] >= 0
    assert [th for th, _ in conv["cross_coupling"]] == [45.0, 90.0, 120.0]
    assert rec["prediction"] in ("stripes", "squares", "hexagons", "none",
                                 "none stable at cubic order")
    assert rec["amplitude_slope"] == pytest.approx(-rec["sigma1"] / rec["landau_stripes"])


@pytest.mark.parametrize("argv", [
    ["--Mt", "-3"],
    ["--Mt", "nan"],
    ["--Mt", "3", "--theta", "0,90"],
    ["--Mt", "3", "--theta", "abc"],
    ["--Mt", "3", "--theta", "200"],
    ["--Mt", "3", "--surface", "wavy"],
    ["--Mt", "3", "--Qt-range", "5"],
    ["--Mt", "3", "--xtol", "0"],
    ["--Mt", "3", "--cells", "2"],
    ["--Mt", "3", "--degree", "1"],
])
def test_bad_input_one_error_line_exit_2(capsys, argv):
    code, out, err = run(capsys, "wnl", *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")


@pytest.mark.slow
def test_no_onset_in_range_is_an_error(capsys):
    code, out, err = run(capsys, "wnl", "--Mt", "3", "--Qt-range", "10:20", "--Qt-step", "5")
    assert code == 1 and out == ""
    assert err.startswith("error: ") and "does not cross zero" in err
