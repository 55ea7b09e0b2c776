"""Every scenario file in scenarios/ loads and simulates one second headless, the robot standing,
with nothing printed by PyBullet (issue 3)."""


import numpy as np
import pytest

from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.studies.runner import run_scenario

from support.fds import BANNER, captured_fds
from support.paths import REPO_ROOT

SCENARIOS = sorted(p.stem for p in (REPO_ROOT / "scenarios").glob("*.yaml"))
STANDING = ["duration_s=1.0", "command.forward_mps=0.0", "command.lateral_mps=0.0", "command.yaw_rate_deg_s=0.0"]


@pytest.mark.sim
@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_simulates_one_second_standing_silently(name):
    scenario = load_scenario(name, STANDING)
    with captured_fds() as printed:
        result = run_scenario(scenario)
    text = "".join(printed).replace(BANNER, "").strip()
    assert text == "", f"{name}: PyBullet printed {text[:300]!r}"
    assert result.status == "completed", result.message
    assert len(result.series["t_s"]) == round(1.0 * scenario.sim.control_rate_hz)
    # standing: the feet carry the robot and the body stays up
    assert result.series["contact"][-1].sum() >= 5
    assert np.all(result.series["body_pos_m"][:, 2] > result.series["foot_world_m"][:, :, 2].min(axis=1) + 0.08)
