"""The error model (issue 25, item 3): bad input is :class:`InputError` -- one line, exit 2 -- and nothing else is.

A bug injected into a plug-in (a ValueError or a KeyError at its 5th control step) surfaces as a bug:
a traceback and an exit status that is neither 0 nor 2, never "bad input" and never status ``diverged``,
on the single-run path (``weaver run``) and through the worker pool of the batch commands (``compare``).
"""

from __future__ import annotations

import pickle
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.config.loader import ConfigError
from weaver_sandbox.config.scenario import ScenarioError
from weaver_sandbox.core.errors import MAX_LINE_CHARS, InputError, one_line
from weaver_sandbox.hardware.config import HardwareConfigError
from weaver_sandbox.io.outdir.records import OutDirError
from weaver_sandbox.io.video import VideoPathError
from weaver_sandbox.studies.batch.pool import PoolError
from weaver_sandbox.studies.batch.spec import ExperimentInputError
from weaver_sandbox.studies.reproduce.readme import ReadmeError
from weaver_sandbox.studies.sweep.model import SweepError

from support.paths import REPO_ROOT

BUGGY = '''
from weaver_sandbox.core.controllers.position import PositionLegController


class Buggy(PositionLegController):
    """The position controller with a bug: it raises {error} at its 5th step."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.steps = 0

    def step(self, obs, ctx):
        self.steps += 1
        if self.steps == 5:
            raise {error}
        return super().step(obs, ctx)
'''

ERRORS = ["ValueError('injected bug')", "KeyError('injected bug')"]


def _buggy_plugin(folder: Path, error: str) -> Path:
    path = folder / "buggy.py"
    path.write_text(BUGGY.format(error=error))
    return path


def _cli(args, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "weaver_sandbox.entry", *args], capture_output=True, text=True,
                          cwd=cwd, env={"PYTHONPATH": str(REPO_ROOT), "PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg"},
                          timeout=600)


def _is_a_bug_report(status: int, stderr: str) -> None:
    assert status not in (0, 2), stderr[-2000:]
    assert "Traceback" in stderr and "injected bug" in stderr, stderr[-2000:]
    assert "diverged" not in stderr, stderr[-2000:]


@pytest.mark.parametrize("error", ERRORS)
def test_a_plugin_raising_mid_run_is_a_traceback_not_bad_input_or_divergence(error, tmp_path):
    _buggy_plugin(tmp_path, error)
    done = _cli(["run", "flat", "--controller", "buggy.py:Buggy", "--duration", "0.5", "--no-plots",
                 "--out", str(tmp_path / "r")], cwd=tmp_path)
    _is_a_bug_report(done.returncode, done.stderr)
    assert not (tmp_path / "r" / "metrics.json").exists()  # no run recorded as "diverged"


@pytest.mark.parametrize("error", ERRORS)
def test_a_plugin_raising_mid_run_in_the_cli_runner_is_an_exception_not_exit_2(error, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _buggy_plugin(tmp_path, error)
    res = CliRunner().invoke(main, ["run", "flat", "--controller", "buggy.py:Buggy", "--duration", "0.5",
                                    "--no-plots", "--out", str(tmp_path / "r")])
    assert res.exit_code not in (0, 2), res.output
    assert type(res.exception).__name__ == error.split("(")[0] and "injected bug" in str(res.exception)


def test_a_plugin_raising_in_a_worker_process_is_a_traceback_not_bad_input_or_divergence(tmp_path):
    _buggy_plugin(tmp_path, ERRORS[0])
    done = _cli(["compare", "flat", "--controllers", "buggy.py:Buggy", "--runs", "2", "--workers", "2",
                 "--duration", "0.5", "--no-plots", "--out", str(tmp_path / "c")], cwd=tmp_path)
    _is_a_bug_report(done.returncode, done.stderr)
    assert not (tmp_path / "c").exists()


def test_bad_input_is_still_one_line_and_exit_2(tmp_path):
    res = CliRunner().invoke(main, ["run", "flat", "--set", "terrain.no_such_key=1", "--out", str(tmp_path / "r")])
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1, res.output
    assert "terrain.no_such_key" in res.output


@pytest.mark.parametrize("cls", [ConfigError, ScenarioError, SweepError, ExperimentInputError, HardwareConfigError,
                                 OutDirError, VideoPathError, ReadmeError, PoolError])
def test_every_bad_input_class_is_an_input_error(cls):
    assert issubclass(cls, InputError) and issubclass(cls, ValueError)


def test_an_input_error_names_file_key_problem_on_one_bounded_line():
    err = InputError("must be\n  > 0", file="s.yaml", key="servo.p_gain")
    assert (err.file, err.key, err.problem) == ("s.yaml", "servo.p_gain", "must be\n  > 0")
    assert str(err) == "s.yaml: servo.p_gain: must be > 0"
    assert len(str(InputError("x" * 10**6))) == MAX_LINE_CHARS
    assert one_line("a" * 50 + "b" * 50, 21) == "a" * 9 + "..." + "b" * 9


def test_a_config_error_keeps_every_problem_and_the_first_as_key_and_problem():
    err = ScenarioError("s.yaml", [("a.b", "bad"), ("c", "worse")])
    assert (err.file, err.key, err.problem, err.problems) == ("s.yaml", "a.b", "bad", [("a.b", "bad"), ("c", "worse")])
    assert str(err) == "s.yaml: a.b: bad; c: worse"


def test_an_input_error_crosses_a_process_boundary_whole():
    """A worker hands its error to the parent pickled; the subclass and its attributes survive."""
    for err in (ScenarioError("s.yaml", [("a", "bad")]), SweepError("p", file="w.yaml", key="grid")):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err) and back.__dict__ == err.__dict__


def test_a_plugin_raising_in_a_sweep_worker_fails_that_run_not_diverged_not_exit_2(tmp_path):
    """A sweep keeps going past a failing run (it stays to do, reported with its exception type) and
    exits 1 at the end: the bug is named, not recorded as a run that diverged."""
    _buggy_plugin(tmp_path, ERRORS[0])
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"controller": {"leg": "buggy.py:Buggy"}, "duration_s": 0.5}))
    (tmp_path / "sw.yaml").write_text(yaml.safe_dump({"base": "s.yaml", "seeds": 2}))
    done = _cli(["sweep", str(tmp_path / "sw.yaml"), "--workers", "2", "--no-plots", "--out", str(tmp_path / "o")],
                cwd=tmp_path)
    assert done.returncode == 1, done.stderr[-2000:]
    assert "ValueError: injected bug" in done.stderr and "diverged" not in done.stdout + done.stderr
    assert not list((tmp_path / "o" / "runs").glob("*.json"))
