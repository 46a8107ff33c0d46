"""The same answers on every supported dolfinx (Debian 12: 0.5, 13: 0.9, unstable: 0.11).

tests/data/release_reference.json holds H/d_p at A and B and the leading eigenvalues at
A (K_x = 0, 0.5) and B (K_x = 1.0, 2.2), computed once with the CLI defaults (its
"provenance" says on which stack). Every release must reproduce them: H/d_p to 1e-10
relative, the eigenvalues to 1e-8. A physics edit moves these numbers on purpose: then
re-record the file (a regression test, not a consistency test) with

    .venv/bin/python tests/test_release_reference.py --record
"""

import json
from pathlib import Path

import pytest
from conftest import cli_json


pytestmark = pytest.mark.regression
REFERENCE = json.loads((Path(__file__).resolve().parents[1] / "data" / "release_reference.json").read_text())


POINTS = [("3.0", "19.83"), ("4.75", "51.31")]
CASES = [("3.0", "19.83", "0.0"), ("3.0", "19.83", "0.5"), ("4.75", "51.31", "1.0"),
         ("4.75", "51.31", "2.2")]




@pytest.mark.parametrize("point", sorted(REFERENCE["base"]))
def test_bed_height_matches_the_stored_value(point):
    Mt, Qt = point.split(",")
    got = cli_json("base", "--Mt", Mt, "--Qt", Qt, "--json")["H_over_dp"]
    want = REFERENCE["base"][point]
    assert abs(got - want) <= 1e-10 * want, (got, want)


@pytest.mark.parametrize("case", REFERENCE["leading"], ids=lambda c: f"{c['Mt']},{c['Qt']},K={c['K']}")
def test_leading_eigenvalue_matches_the_stored_value(case):
    got = cli_json("eig", "--Mt", str(case["Mt"]), "--Qt", str(case["Qt"]), "--K", str(case["K"]),
                   "--json")["leading"]
    assert abs(complex(got["re"], got["im"]) - complex(case["re"], case["im"])) <= 1e-8, (got, case)


def record(path=Path(__file__).resolve().parents[1] / "data" / "release_reference.json"):
    """Recompute every stored value with the CLI defaults and write the file."""
    from fem_granular.core import compat
    from fem_granular.core.files import write_json

    out = {"provenance": f"recorded with {compat.version_string()} (CLI defaults)",
           "base": {f"{Mt},{Qt}": cli_json("base", "--Mt", Mt, "--Qt", Qt, "--json")["H_over_dp"]
                    for Mt, Qt in POINTS},
           "leading": []}
    for Mt, Qt, K in CASES:
        lead = cli_json("eig", "--Mt", Mt, "--Qt", Qt, "--K", K, "--json")["leading"]
        out["leading"].append({"Mt": float(Mt), "Qt": float(Qt), "K": float(K),
                               "re": lead["re"], "im": lead["im"]})
    write_json(path, out)
    print(f"wrote {path}")


if __name__ == "__main__":
    import sys

    if sys.argv[1:] == ["--record"]:
        record()
    else:
        print("usage: python tests/test_release_reference.py --record")
