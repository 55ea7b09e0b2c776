"""Exit status of an interrupted command, the same for every command: Ctrl-C (SIGINT) 130, SIGTERM 143,
one line, no traceback, no staging folder left (issue 15)."""

import os
import signal
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.cli.common import EXIT_SIGINT, EXIT_SIGTERM


def _interrupting(monkeypatch, action):
    from weaver_sandbox.studies import runner

    def run_scenario(*args, **kwargs):
        action()
        time.sleep(30)  # a signal handler raises before this ends
        raise AssertionError("not interrupted")

    monkeypatch.setattr(runner, "run_scenario", run_scenario)


def test_ctrl_c_in_run_exits_130(tmp_path, monkeypatch):
    def ctrl_c():
        raise KeyboardInterrupt

    _interrupting(monkeypatch, ctrl_c)
    res = CliRunner().invoke(main, ["run", "flat", "--out", str(tmp_path / "x")])
    assert res.exit_code == EXIT_SIGINT == 130 and "interrupted" in res.output and not list(tmp_path.iterdir())


def test_sigterm_in_run_exits_143(tmp_path, monkeypatch):
    _interrupting(monkeypatch, lambda: os.kill(os.getpid(), signal.SIGTERM))
    res = CliRunner().invoke(main, ["run", "flat", "--out", str(tmp_path / "x")])
    assert res.exit_code == EXIT_SIGTERM == 143 and "terminated" in res.output
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL  # the handler is only there while a command runs


def _simulating(proc: subprocess.Popen, timeout_s: float = 300.0) -> bool:
    """True once the process has loaded PyBullet (the command body runs: its signal handling is in place)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            with open(f"/proc/{proc.pid}/maps") as f:
                if "pybullet" in f.read():
                    return True
        except OSError:
            pass
        time.sleep(0.2)
    return False


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc to see the simulation start")
@pytest.mark.parametrize("sig,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_to_a_real_run_gives_its_exit_status(tmp_path, sig, status):
    cmd = [sys.executable, "-m", "weaver_sandbox", "run", "flat", "--duration", "120", "--no-plots",
           "--out", str(tmp_path / "x")]
    env = os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert _simulating(proc), proc.communicate()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_sigterm_to_a_sweep_exits_143_and_keeps_finished_runs(tmp_path):
    import yaml

    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(yaml.safe_dump({"name": "tiny", "base": "flat", "set": ["duration_s=2"],
                                          "grid": {"command.forward_mps": [0.02, 0.04, 0.06, 0.08]}}))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "weaver_sandbox", "sweep", str(sweep_file), "--workers", "1", "--no-plots",
           "--out", str(out)]
    env = os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None and not list((out / "runs").glob("*.json")):
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "run the same command again" in err
    done = len(list((out / "runs").glob("*.json")))
    res = CliRunner().invoke(main, ["sweep", str(sweep_file), "--workers", "1", "--no-plots", "--out", str(out)])
    assert res.exit_code == 0 and f"{done} done before" in res.output, res.output


def test_a_ctrl_c_out_of_nested_python_source_still_exits_130(tmp_path):
    """CPython marks a KeyboardInterrupt that leaves a nested ``PyRun_*`` call (C code running Python source)
    as unhandled, and a ``python -m`` process then kills itself with SIGINT at exit (status -2) although the
    command caught the interrupt and chose 130; seen in about 4 % of SIGINTs sent as PyBullet loads."""
    out = tmp_path / "x"
    (tmp_path / "ki_probe.py").write_text(
        "import ctypes\n"
        "from weaver_sandbox.studies import runner\n"
        "def run_scenario(*args, **kwargs):\n"
        "    ctypes.pythonapi.PyRun_SimpleString(b'raise KeyboardInterrupt')  # marks, prints, swallows it\n"
        "    raise KeyboardInterrupt  # the Ctrl-C the command handles\n"
        "runner.run_scenario = run_scenario\n"
        "import sys\n"
        f"sys.argv = ['weaver', 'run', 'flat', '--no-plots', '--out', {str(out)!r}]\n"
        "from weaver_sandbox.entry import main\n"
        "main()\n", encoding="utf-8")
    env = os.environ | {"PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    proc = subprocess.run([sys.executable, "-m", "ki_probe"], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == EXIT_SIGINT, (proc.returncode, proc.stderr[-2000:])
    assert proc.stderr.strip().splitlines()[-1].startswith("interrupted (Ctrl-C): nothing written")
    assert not out.exists()
