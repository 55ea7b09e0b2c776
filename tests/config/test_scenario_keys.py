"""The scenario-key reference (docs/scenario-keys.md) is generated from the declarations and committed;
this fails when a declaration changed and the file was not regenerated
(``python -m weaver_sandbox.config.keys``)."""

from weaver_sandbox.config import keys
from weaver_sandbox.core.controllers.impedance import ImpedanceParams
from weaver_sandbox.core.params import param_specs


def test_committed_reference_is_up_to_date():
    assert keys.KEYS_DOC.read_text(encoding="utf-8") == keys.markdown(), \
        "docs/scenario-keys.md is stale: run python -m weaver_sandbox.config.keys"


def test_reference_names_every_plugin_parameter_with_unit_and_bounds():
    text = keys.markdown()
    for spec in param_specs(ImpedanceParams):
        assert f"`controller.leg_params.{spec.name}`" in text
    c = ImpedanceParams().c_virt_n_per_m
    assert f"| `controller.leg_params.c_virt_n_per_m` | number | {c!r} | > 0 | N/m |" in text
    assert "| `name` | string | required |" in text


def test_listing_line_shows_default_unit_bounds_and_description():
    line = next(line for line in keys.param_lines(param_specs(ImpedanceParams)) if line.startswith("c_virt_n_per_m"))
    assert f"= {ImpedanceParams().c_virt_n_per_m!r}" in line and "[N/m]" in line
    assert "> 0" in line and "virtual stiffness" in line
