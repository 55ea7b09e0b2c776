"""``weaver analyze``: every option value is analysed or refused in one line, exit 2, within seconds;
no hang, no traceback, no screens of RuntimeWarnings (each bound's reason: weaver_sandbox/cli/analyze_model.py)."""

import warnings

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main


def _analyze(command, tmp_path, *args):
    out = tmp_path / "o"
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a RuntimeWarning is a failure, not a screen of text
        res = CliRunner().invoke(main, ["analyze", command, "--out", str(out), *args])
    return res, out


def _one_line_exit_2(res, out, needle):
    assert res.exit_code == 2, (res.output, res.exception)
    assert "Traceback" not in res.output and "Warning" not in res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and len(lines[0]) < 400, res.stderr
    assert not out.exists()


@pytest.mark.parametrize(("args", "needle"), [
    (["--damping", "1e5"], "--damping"),        # was: > 120 s
    (["--rate", "1e6"], "--rate"),              # was: > 120 s
    (["--rate", "1e9"], "--rate"),              # was: MemoryError (79.7 GiB)
    (["--damping", "1e9"], "--damping"),        # was: scipy traceback
    (["--stiffness", "1e-300"], "--stiffness"),  # was: ZeroDivisionError
    (["--omega0", "1e-300"], "--omega0"),       # was: ZeroDivisionError
    (["--mass", "1e-300"], "--mass"),           # was: LinAlgError
    (["--omega0", "1e9"], "--omega0"),          # was: exit 0 with RuntimeWarnings
    (["--time-scale", "1e9"], "--time-scale"),
    (["--p-gain", "1e300"], "--p-gain"),
    (["--ground-stiffness", "1e300"], "--ground-stiffness"),
    (["--friction-scale", "1e300"], "--friction-scale"),
    (["--stride-hz", "1e9"], "--stride-hz"),
    (["--rate", "1e-9"], "--rate"),
    (["--rate", "0.01"], "--rate"),             # was: IndexError (the bode band above Nyquist)
    (["--omega0", "0.01", "--damping", "10", "--rate", "1000"], "ticks"),  # too many samples of the step
])
def test_impedance_refuses_extreme_values_in_one_line(tmp_path, args, needle):
    res, out = _analyze("impedance", tmp_path, *args)
    _one_line_exit_2(res, out, needle)


@pytest.mark.parametrize("args", [
    ["--omega0", "100"],  # the RK4 map at 38 Hz is unstable: reported, without warnings
    ["--damping", "10", "--stiffness", "1e6"],
    ["--rate", "0.1", "--omega0", "100", "--time-scale", "100", "--stride-hz", "10"],  # was: IndexError in bode
    ["--rate", "1000", "--damping", "0", "--omega0", "0.01", "--time-scale", "100", "--stride-hz", "0.01"],
])
def test_impedance_at_the_bounds_is_computed_without_warnings(tmp_path, args):
    res, out = _analyze("impedance", tmp_path, *args)
    assert res.exit_code == 0, (res.output, res.exception)
    assert "Warning" not in res.output and (out / "impedance.json").is_file()


@pytest.mark.parametrize(("args", "needle"), [
    (["--t0", "1e9"], "--t0"),                  # was: > 60 s
    (["--window", "1e9"], "--window"),          # was: > 60 s
    (["--stiffness", "1e-300"], "--stiffness"),  # was: ZeroDivisionError
    (["--omega0", "0.01"], "--t0"),             # its automatic t0 would be 400 s of simulation
    (["--damping", "1e9"], "--damping"),
    (["--time-scale", "1e9"], "--time-scale"),
])
def test_bridge_refuses_extreme_values_before_simulating(tmp_path, args, needle):
    res, out = _analyze("bridge", tmp_path, *args)
    _one_line_exit_2(res, out, needle)
