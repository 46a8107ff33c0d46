"""The lists of Material fields come from Material (issue 27): the sensitivities' names,
neutral's dQ_tc/dp keys and the CLI flags follow the fields, and the fields declared as used
by the forms (`parameter(..., forms=True)`, the default) are exactly those whose constant the
compiled forms contain, so no field the physics uses lacks a sensitivity and none that it
ignores gets a zero one."""

import dataclasses

import pytest
import ufl
from ufl.algorithms import extract_type

from fem_granular.base import residual_form
from fem_granular.chiefs import CHIEF_PARAMS, CRITICAL_PARAMS
from fem_granular.core import OPERATING_POINT, SWEEP_RESOLUTION, Material
from fem_granular.eigen import MATERIAL_FIELDS, PARAMS, StabilityProblem


def _constants(*forms):
    return {id(c) for f in forms for c in extract_type(f, ufl.Constant)}


@pytest.mark.consistency
@pytest.mark.parametrize("surface", ["flat", "moving"])
def test_fields_used_by_the_forms_are_the_sensitivity_fields(surface):
    P = StabilityProblem(SWEEP_RESOLUTION, surface=surface)
    base = residual_form(P.base_fn, P.Mt, P.Qt, P.params, P.base_solver.imesh, P.degree)
    used = _constants(P.A_form, P.B_form, base)
    in_forms = {f.name for f in dataclasses.fields(Material) if id(getattr(P.params, f.name)) in used}
    assert in_forms == set(MATERIAL_FIELDS.values())


@pytest.mark.contract
def test_names_follow_the_fields():
    fields = Material.form_fields()
    assert MATERIAL_FIELDS == fields
    assert PARAMS == (*OPERATING_POINT, *fields)
    assert CRITICAL_PARAMS == ("Mt", *fields) and CHIEF_PARAMS == ("K", "Qt", *CRITICAL_PARAMS)
    # the JSON name is the flag without its dashes, else the field's name
    for f in dataclasses.fields(Material):
        flag = f.metadata.get("flag")
        assert Material.json_name(f.name) == (flag.lstrip("-") if flag else f.name)
    # table 1's names are kept exactly (a contract)
    assert list(fields.items())[:5] == [("ep", "e_p"), ("ew", "e_w"), ("phi", "phi"),
                                        ("alpha", "alpha"), ("vm", "v_m")]


@pytest.mark.contract
def test_a_new_field_gets_its_names_with_no_other_edit():
    from fem_granular.core import parameter

    Sub = dataclasses.make_dataclass(
        "Sub", [("beta", float, parameter(0.0, "--beta", "plate loss", (0.0, 1e3, False, False))),
                ("kappa", float, 0.0),
                ("scale", float, parameter(1.0, "--scale", forms=False))],
        bases=(Material,), frozen=True)
    fields = Sub.form_fields()
    assert fields["beta"] == "beta" and fields["kappa"] == "kappa" and "scale" not in fields
    assert "--beta" in {flag for flag, _, _ in Sub.cli_fields()}
    Clash = dataclasses.make_dataclass("Clash", [("K", float, 0.0)], bases=(Material,), frozen=True)
    with pytest.raises(ValueError, match="clash"):
        Clash.form_fields()
