"""The README's hand-written prose quotes parameter values (not measurements: those are generated,
see tests/test_claims.py); each quoted value must be the one the code uses."""

import re

from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE
from weaver_sandbox.core.metrics.cot import ELECTRONICS_POWER_W
from weaver_sandbox.sim.materials import RUBBER_ON

from support.paths import REPO_ROOT

README = (REPO_ROOT / "README.md").read_text(encoding="utf-8")


def _g(value: float) -> str:
    return f"{value:g}"


def test_quoted_carpet_friction_is_the_material_table():
    carpet = RUBBER_ON["carpet"]
    lo, hi = carpet.mu_static_range
    assert f"mu_s {_g(carpet.mu_static)} (range {lo:.1f}-{hi:.1f})" in README
    assert f"mu_k {_g(carpet.mu_kinetic)}" in README


def test_quoted_defaults_are_the_code_defaults():
    assert f"the default {_g(DEFAULT_TIME_SCALE)} is the largest" in README
    assert f"plus {_g(ELECTRONICS_POWER_W)} W for the on-board PC" in README


def test_readme_quotes_no_hand_copied_timings():
    perf = README[README.index("## Performance"):]
    begin, end = perf.index("<!-- performance:begin"), perf.index("<!-- performance:end -->")
    generated, by_hand = perf[begin:end], perf[:begin] + perf[end:]
    assert not re.search(r"\|\s*[0-9.]+\s*\|\s*[0-9.]+\s*\|", by_hand)  # no table of measured numbers
    assert "docs/performance/converge.json" in generated  # the numbers there come from the committed record
