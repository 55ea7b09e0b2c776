"""A plug-in file (or module) whose own code fails while it is imported or built -- a syntax error, an
exception, sys.exit -- is one line naming the key and the failure, exit 2, before any run (issue 15).
Before: a SyntaxError / RuntimeError traceback (exit 1), exit 3 with no output for sys.exit(3) at
import, and exit 0 with no output and no results for sys.exit(0) in a constructor."""

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main

CONTROLLER = '''
from dataclasses import dataclass

from weaver_sandbox.core.controllers.protocol import LEG


@dataclass(frozen=True)
class P:
    pass


class Fine:
    kind = LEG
    Params = P

    def __init__(self, *, dt_s, rng, params=None):
        pass


class ExitsInInit(Fine):
    def __init__(self, *args, **kwargs):
        import sys
        sys.exit(0)


class ParamsNotADataclass(Fine):
    Params = int
'''

FILES = {
    "syntax.py": "def (:\n",
    "raises.py": "raise RuntimeError('boom at import')\n",
    "exits.py": "import sys\nsys.exit(3)\n",
    "variants.py": CONTROLLER,
}


@pytest.fixture
def plugins(tmp_path):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    return tmp_path


def _run(*args):
    return CliRunner().invoke(main, ["run", *args, "--duration", "0.5", "--no-plots"])


@pytest.mark.parametrize("target, problem", [
    ("syntax.py:X", "failed to import: SyntaxError: invalid syntax"),
    ("raises.py:X", "failed to import: RuntimeError: boom at import"),
    ("exits.py:X", "failed to import: it called sys.exit(3)"),
    ("variants.py:ExitsInInit", "failed to build: it called sys.exit(0)"),
    ("variants.py:ParamsNotADataclass", "must define a Params dataclass (got <class 'int'>)"),
])
def test_a_failing_plug_in_on_the_command_line_is_one_line_and_exit_2(plugins, target, problem):
    out = plugins / "out"
    res = _run("flat", "--controller", str(plugins / target), "--out", str(out))
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2, res.output
    assert len(lines) == 1 and "controller.leg" in lines[0] and problem in lines[0], res.output
    assert not out.exists()


@pytest.mark.parametrize("key, target", [("controller: {leg: %s}", "syntax.py:X"),
                                         ("terrain: {type: %s}", "raises.py:X"),
                                         ("controller: {leg: %s}", "exits.py:X")])
def test_a_failing_plug_in_named_in_a_scenario_file_is_one_line_and_exit_2(plugins, key, target):
    scenario = plugins / "s.yaml"
    scenario.write_text("name: s\n" + key % target + "\n")
    res = _run(str(scenario), "--out", str(plugins / "out"))
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and "failed to import" in lines[0], res.output
    assert str(scenario.name) in lines[0] and "Traceback" not in res.output
