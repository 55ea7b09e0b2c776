"""One home per fact (issue 25): the bus rate, physics rate, encoder and current units and the robot's mass
are written only in the facts layer (core/paper.py and core/dynamixel/); the URDF, the servo model and the
hardware emulator read the one identified parameter set of each servo type."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from weaver_sandbox.core.dynamixel import identified
from weaver_sandbox.core.dynamixel.datasheet import MX64, MX106, SERVOS
from weaver_sandbox.core.robot import N_JOINTS, WEAVER

from support.paths import PACKAGE_DIR

#: The facts layer: the only homes of the facts below.
FACTS_LAYER = ("core/paper.py", "core/dynamixel/")
#: Bus rate 38 Hz, its 30-fold physics rate 1140 Hz, encoder ticks, current unit (A), mass (kg).
FACT_VALUES = (38.0, 1140.0, 4096.0, 3.36e-3, 7.03)
#: Module-level names whose value equals a fact by coincidence (a different quantity), with the reason.
COINCIDENCES = {
    "MAX_PATH_CHARS": "config/scenario.py: longest path accepted, characters (PATH_MAX)",
    "NESM_CHUNK": "core/metrics/stability.py: rows per vectorised chunk",
    "MAX_SIDE_PX": "io/video.py: largest video frame side, pixels",
    "READ_CHUNK_BYTES": "hardware/emulator/server.py: largest pty read, bytes",
}


def _is_fact(node: ast.AST) -> bool:
    if not isinstance(node, ast.Constant) or isinstance(node.value, bool):
        return False
    return isinstance(node.value, int | float) and any(np.isclose(node.value, v, rtol=1e-12, atol=0.0)
                                                        for v in FACT_VALUES)


def _coincidence_nodes(tree: ast.Module) -> set[int]:
    """ids of the constants that are the whole value of a module-level ``NAME = value`` in COINCIDENCES."""
    out = set()
    for stmt in tree.body:
        targets = (stmt.targets if isinstance(stmt, ast.Assign)
                   else [stmt.target] if isinstance(stmt, ast.AnnAssign) else [])
        names = {t.id for t in targets if isinstance(t, ast.Name)}
        if names & COINCIDENCES.keys() and isinstance(stmt.value, ast.Constant):
            out.add(id(stmt.value))
    return out


def bare_facts(path: Path, root: Path = PACKAGE_DIR) -> list[str]:
    """``file:line value`` of every numeric literal in ``path`` equal to a fact (comments and docstrings are
    not numeric literals, so they never count; ``1.0 / 38.0`` does)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    allowed = _coincidence_nodes(tree)
    rel = path.relative_to(root).as_posix()
    hits = sorted((n.lineno, n.col_offset, n.value) for n in ast.walk(tree) if _is_fact(n) and id(n) not in allowed)
    return [f"{rel}:{line} {value!r}" for line, _, value in hits]


def test_no_bare_fact_outside_the_facts_layer():
    files = [p for p in sorted(PACKAGE_DIR.rglob("*.py"))
             if not p.relative_to(PACKAGE_DIR).as_posix().startswith(FACTS_LAYER)]
    found = [hit for p in files for hit in bare_facts(p)]
    assert not found, "facts re-typed outside core/paper.py and core/dynamixel/ (import them):\n" + "\n".join(found)


def test_the_scan_sees_a_division_and_ignores_comments(tmp_path):
    f = tmp_path / "probe.py"
    f.write_text('"""38 Hz and 4096 in a docstring."""\n# 7.03 kg in a comment\nDT = 1.0 / 38.0\nI = 3.36e-3\n'
                 'MAX_SIDE_PX = 4096\n')
    assert bare_facts(f, tmp_path) == ["probe.py:3 38.0", "probe.py:4 0.00336"]


def test_the_facts_layer_itself_holds_the_values():
    from weaver_sandbox.core import paper
    from weaver_sandbox.core.dynamixel import units
    from weaver_sandbox.sim.engine import REFERENCE_PHYSICS_RATE_HZ

    assert (paper.SERVO_BUS_RATE_HZ, paper.MASS_KG) == (38.0, 7.03)
    assert (units.TICKS_PER_REV, units.CURRENT_UNIT_A) == (4096, 3.36e-3)
    assert REFERENCE_PHYSICS_RATE_HZ == 1140.0


@pytest.mark.parametrize("spec", [MX64, MX106], ids=lambda s: s.model)
def test_one_parameter_set_per_servo_type(spec):
    """The spec's motor constants are the identified set itself (no second set)."""
    p = identified.servo_parameters(spec)
    assert p is identified.IDENTIFIED[spec.model]
    assert (spec.kt_nm_per_a, spec.resistance_ohm, spec.armature_kg_m2) == (
        p.motor.kt_nm_per_a, p.motor.resistance_ohm, p.motor.armature_kg_m2)


def test_urdf_servo_model_and_emulator_read_the_one_set():
    from weaver_sandbox.core import mass_model
    from weaver_sandbox.core.kinematics import nominal_stance_q
    from weaver_sandbox.hardware.emulator import servo as emu
    from weaver_sandbox.sim.servo_model import ServoBank

    specs = [WEAVER.servo(j) for j in range(N_JOINTS)]
    sets = [identified.IDENTIFIED[s.model] for s in specs]
    armature = np.array([p.motor.armature_kg_m2 for p in sets])
    # URDF (through the mass model): six legs add J about each joint axis and J/2 about the two others.
    q = nominal_stance_q()
    extra = (mass_model.composite_inertia(q, armature=True).inertia_kg_m2
             - mass_model.composite_inertia(q, armature=False).inertia_kg_m2)
    assert np.trace(extra) == pytest.approx(12 * armature.sum(), rel=1e-12)
    # Servo model: the same motor constants.
    bank = ServoBank(specs)
    np.testing.assert_array_equal(bank.armature_kg_m2, armature)
    np.testing.assert_array_equal(bank.kt_nm_per_a, [p.motor.kt_nm_per_a for p in sets])
    np.testing.assert_array_equal(bank.resistance_ref_ohm, [p.motor.resistance_ohm for p in sets])
    # Emulator: heats the identified resistance from the servo model's ambient temperature.
    assert emu.AMBIENT_C == identified.AMBIENT_C == bank.thermal.ambient_c
    for spec in SERVOS.values():
        assert spec.resistance_ohm == identified.IDENTIFIED[spec.model].motor.resistance_ohm
