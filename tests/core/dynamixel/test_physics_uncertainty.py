"""The uncertainty scale factors: defaults leave the identified parameters untouched, factors scale
exactly the documented fields, the scenario section validates and reaches the servo bank."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydantic import ValidationError

from weaver_sandbox.config.sections import PhysicsUncertainty, Sim
from weaver_sandbox.core.dynamixel.datasheet import MX64, MX106
from weaver_sandbox.core.dynamixel.identified import BUDGET_TERMS, scaled_parameters, servo_parameters
from weaver_sandbox.studies.runner import servo_units


def test_defaults_are_identity():
    u = Sim().uncertainty
    assert u == PhysicsUncertainty()
    for spec in (MX64, MX106):
        p = servo_parameters(spec)
        assert scaled_parameters(p, **u.servo_scales()) is p


@pytest.mark.parametrize("spec", [MX64, MX106])
def test_thermal_scales_resistance_capacity_and_time_constants(spec):
    p = servo_parameters(spec)
    q = scaled_parameters(p, thermal_resistance=1.3, thermal_capacity=0.7)
    assert q.thermal.rth_winding_housing_k_per_w == pytest.approx(1.3 * p.thermal.rth_winding_housing_k_per_w)
    assert q.thermal.rth_housing_ambient_k_per_w == pytest.approx(1.3 * p.thermal.rth_housing_ambient_k_per_w)
    assert q.thermal.winding_capacity_j_per_k == pytest.approx(0.7 * p.thermal.winding_capacity_j_per_k)
    assert q.thermal.housing_capacity_j_per_k == pytest.approx(0.7 * p.thermal.housing_capacity_j_per_k)
    assert q.thermal.tau_housing_s == pytest.approx(0.91 * p.thermal.tau_housing_s)
    assert q.motor == p.motor


@pytest.mark.parametrize("spec", [MX64, MX106])
def test_gear_friction_scales_budget_terms_only(spec):
    p = servo_parameters(spec)
    q = scaled_parameters(p, gear_friction=0.7, gear_viscous=1.3)
    for f in dataclasses.fields(p.friction):
        old, new = getattr(p.friction, f.name), getattr(q.friction, f.name)
        factor = 0.7 if f.name in BUDGET_TERMS else 1.3 if f.name == "viscous_nm_s_per_rad" else 1.0
        assert new == pytest.approx(factor * old), f.name
    assert q.thermal == p.thermal


def test_bad_factor_refused():
    with pytest.raises(ValueError, match="> 0"):
        scaled_parameters(servo_parameters(MX64), gear_friction=0.0)
    with pytest.raises(ValidationError):
        PhysicsUncertainty(gear_friction_scale=10.0)
    with pytest.raises(ValidationError):
        PhysicsUncertainty(friction_scale=1.0)


def test_servo_units_apply_the_section():
    u = PhysicsUncertainty(gear_friction_scale=1.2, thermal_resistance_scale=0.8)
    units = servo_units([MX64, MX106], np.ones(2), np.ones(2), u)
    for spec, p in zip([MX64, MX106], units["parameters"], strict=True):
        ref = servo_parameters(spec)
        assert p.friction.load_motor == pytest.approx(1.2 * ref.friction.load_motor)
        assert p.thermal.rth_housing_ambient_k_per_w == pytest.approx(0.8 * ref.thermal.rth_housing_ambient_k_per_w)


def test_scenario_override_reaches_the_section():
    from weaver_sandbox.config.scenario import load_scenario

    sc = load_scenario("flat", overrides=["sim.uncertainty.thermal_capacity_scale=1.3"])
    assert sc.sim.uncertainty.thermal_capacity_scale == 1.3
    assert load_scenario("flat").sim.uncertainty == PhysicsUncertainty()
