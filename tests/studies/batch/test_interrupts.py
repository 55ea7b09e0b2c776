"""Interrupts and kills of the batch commands, run as a user would (a real subprocess, real signals):
workers stop first and die with their parent, nothing is left in the results' parent folder, the exit
status says which signal it was (issue 15). Every wait polls a condition with a long timeout, so the
tests hold on a loaded 2-core machine."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from weaver_sandbox.io import outdir

pytestmark = pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc to watch processes")

LONG_S = 300.0  # the longest any condition is waited for


def wait_for(predicate, timeout_s=LONG_S, period_s=0.05):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(period_s)
    return predicate()


def children(pid: int) -> list[int]:
    """Pids of the spawned worker processes of ``pid`` (not its resource tracker)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (entry / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid and b"spawn_main" in cmdline:
            found.append(int(entry.name))
    return sorted(found)


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def handles_sigint(pid: int) -> bool:
    """True once ``pid`` catches SIGINT (a Python that raises KeyboardInterrupt) or ignores it."""
    try:
        status = dict(line.split(":", 1) for line in Path(f"/proc/{pid}/status").read_text().splitlines())
    except (OSError, ValueError):
        return False
    bit = 1 << (signal.SIGINT - 1)
    return bool((int(status["SigCgt"], 16) | int(status["SigIgn"], 16)) & bit)


def simulating(pid: int) -> bool:
    try:
        return "pybullet" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


class Command:
    """``python -m weaver_sandbox ARGS`` in its own session, output to files (an orphaned worker holding a
    pipe cannot hang the test); every worker seen is killed at the end if it still lives."""

    def __init__(self, tmp_path: Path, *args: str):
        self.err_path = tmp_path / "stderr.txt"
        env = os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)}
        with open(tmp_path / "stdout.txt", "w") as out, open(self.err_path, "w") as err:
            self.proc = subprocess.Popen([sys.executable, "-m", "weaver_sandbox", *args], stdout=out, stderr=err,
                                         env=env, start_new_session=True)
        self.seen: set[int] = set()

    def workers(self) -> list[int]:
        pids = children(self.proc.pid)
        self.seen.update(pids)
        return pids

    def busy_workers(self, n: int) -> list[int]:
        """The worker pids once ``n`` of them simulate (PyBullet loaded)."""
        pids = wait_for(lambda: [p for p in self.workers() if simulating(p)][:n] if len(self.workers()) >= n
                        and sum(map(simulating, self.workers())) >= n else None)
        assert pids, f"no {n} simulating workers: {self.stderr()}"
        return self.workers()

    def finish(self, timeout_s=LONG_S) -> int:
        return self.proc.wait(timeout=timeout_s)

    def stderr(self) -> str:
        return self.err_path.read_text()

    def cleanup(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        for pid in self.seen:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)


@pytest.fixture
def command(tmp_path):
    made = []

    def start(*args):
        made.append(Command(tmp_path, *args))
        return made[-1]

    yield start
    for c in made:
        c.cleanup()


def compare_args(out: Path, duration_s: float = 60.0) -> list[str]:
    return ["compare", "flat", "--controllers", "position", "--runs", "2", "--workers", "2", "--no-plots",
            "--duration", str(duration_s), "--out", str(out)]


def sweep_args(tmp_path: Path, out: Path, duration_s: float = 60.0) -> list[str]:
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({"name": "tiny", "base": "flat", "set": [f"duration_s={duration_s}"],
                                    "grid": {"command.forward_mps": [0.02, 0.04, 0.06, 0.08]}}))
    return ["sweep", str(path), "--workers", "2", "--no-plots", "--out", str(out)]


def results_parent(tmp_path: Path) -> Path:
    parent = tmp_path / "results"
    parent.mkdir()
    return parent


@pytest.mark.parametrize("kind", ["compare", "sweep"])
def test_sigkill_of_the_parent_ends_its_workers_and_its_debris_is_cleaned(tmp_path, command, kind):
    """Before: both workers of a SIGKILLed compare or sweep lived on for good (blocked on their queue)."""
    parent = results_parent(tmp_path)
    out = parent / "X"
    cmd = command(*(compare_args(out) if kind == "compare" else sweep_args(tmp_path, out)))
    workers = cmd.busy_workers(2)
    cmd.proc.send_signal(signal.SIGKILL)
    assert cmd.finish() == -signal.SIGKILL
    assert wait_for(lambda: not any(alive(p) for p in workers), timeout_s=60), "workers outlived their parent"
    notes = outdir.clean_stale_partials(parent)
    if kind == "compare":
        assert len(notes) == 1 and notes[0].startswith("removed"), notes
        assert os.listdir(parent) == []
    else:
        assert notes == [] and os.listdir(parent) == ["X"]


@pytest.mark.parametrize("kind", ["compare", "sweep"])
def test_ctrl_c_while_workers_start_is_one_line_and_exit_130(tmp_path, command, kind):
    """Before: a Ctrl-C (to the whole process group, as a terminal sends it) while a worker was still
    importing printed that worker's 'Fatal Python error' and a traceback."""
    parent = results_parent(tmp_path)
    out = parent / "X"
    cmd = command(*(compare_args(out) if kind == "compare" else sweep_args(tmp_path, out)))
    assert wait_for(cmd.workers, period_s=0.01), cmd.stderr()
    assert wait_for(lambda: any(map(handles_sigint, cmd.workers())), period_s=0.002)
    time.sleep(0.15)  # inside the window (measured 0.1-0.3 s) where a worker's Python runs, its initializer not yet
    os.killpg(cmd.proc.pid, signal.SIGINT)
    assert cmd.finish() == 130, cmd.stderr()
    err = cmd.stderr()
    assert "Traceback" not in err and "Fatal" not in err, err
    assert [line for line in err.splitlines() if line.startswith("interrupted")] == [err.splitlines()[-1]], err
    assert not any(alive(p) for p in cmd.seen)
    assert os.listdir(parent) == ([] if kind == "compare" else ["X"])


REPRODUCE = ["reproduce", "--runs", "1", "--max-duration", "60", "--workers", "2", "--no-run-plots", "--out"]


@pytest.mark.parametrize("kind,sig,status,word", [("compare", signal.SIGTERM, 143, "terminated"),
                                                  ("compare", signal.SIGINT, 130, "interrupted"),
                                                  ("reproduce", signal.SIGTERM, 143, "terminated")])
def test_signal_to_a_busy_batch_stops_workers_then_cleans(tmp_path, command, kind, sig, status, word):
    parent = results_parent(tmp_path)
    cmd = command(*(compare_args(parent / "X") if kind == "compare" else [*REPRODUCE, str(parent / "X")]))
    workers = cmd.busy_workers(2)
    cmd.proc.send_signal(sig)  # the parent only, as `kill` sends it
    assert cmd.finish() == status, cmd.stderr()
    assert not any(alive(p) for p in workers)  # stopped before the parent ended
    last = cmd.stderr().strip().splitlines()[-1]
    assert last.startswith(word) and "nothing written" in last and "Traceback" not in cmd.stderr(), cmd.stderr()
    time.sleep(1.0)  # a worker still writing would recreate the staging folder now
    assert os.listdir(parent) == []


def test_sigterm_to_a_sweep_says_what_it_kept(tmp_path, command):
    parent = results_parent(tmp_path)
    out = parent / "X"
    cmd = command(*sweep_args(tmp_path, out, duration_s=1.0))
    assert wait_for(lambda: list((out / "runs").glob("*.json"))), cmd.stderr()
    cmd.proc.send_signal(signal.SIGTERM)
    assert cmd.finish() == 143, cmd.stderr()
    kept = len(list((out / "runs").glob("*.json")))
    last = cmd.stderr().strip().splitlines()[-1]
    assert last.startswith("terminated (SIGTERM)") and f"{kept} of 4 runs kept" in last, cmd.stderr()
    assert not any(alive(p) for p in cmd.seen)
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]


# ------------------------------------------------------------------------------ Ctrl-C before the command runs


def test_ctrl_c_while_the_command_line_loads_exits_130_not_clicks_1(monkeypatch):
    """Before: a Ctrl-C while the command line was parsed (or before the exit-status wrapper was entered)
    ended in click's 'Aborted!' and exit 1 (measured: a SIGINT 0.3 s after start)."""
    from click.testing import CliRunner

    from weaver_sandbox import cli

    def parsing(self, ctx, args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli.LazyGroup, "parse_args", parsing)
    res = CliRunner().invoke(cli.main, ["run", "flat"])
    assert res.exit_code == 130 and "Aborted" not in res.output and res.output.strip() == "interrupted (Ctrl-C)"


def test_ctrl_c_between_the_guarded_steps_exits_130_not_clicks_aborted(monkeypatch):
    """Before: a Ctrl-C that landed outside the guards of parsing and running (e.g. while the guard's own
    module was first imported) reached click's handler: "Aborted!" and exit 1 (measured once in 7
    SIGINTs 20-250 ms after start). Other aborts keep click's wording and status."""
    from click.testing import CliRunner

    from weaver_sandbox import cli

    def unguarded(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli.LazyGroup, "make_context", unguarded)
    res = CliRunner().invoke(cli.main, ["run", "flat"])
    assert res.exit_code == 130 and "Aborted" not in res.output and res.output.strip() == "interrupted (Ctrl-C)"

    def end_of_input(self, *args, **kwargs):
        raise EOFError

    monkeypatch.setattr(cli.LazyGroup, "make_context", end_of_input)
    res = CliRunner().invoke(cli.main, ["run", "flat"])
    assert res.exit_code == 1 and res.output.strip() == "Aborted!"


def test_ctrl_c_while_the_installed_script_imports_the_command_line_is_one_line_and_130():
    """Before: the installed ``weaver`` script imported ``weaver_sandbox.cli`` itself, outside any guard,
    so a Ctrl-C in that first ~0.2 s printed a KeyboardInterrupt traceback and exit 1. The script is run
    as pip writes it, from the installed entry point, with the import of the command line interrupted."""
    from importlib.metadata import entry_points

    (script,) = entry_points(group="console_scripts", name="weaver")
    stub = ("import sys\n"
            "class Interrupt:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name == 'weaver_sandbox.cli':\n"
            "            raise KeyboardInterrupt\n"
            "sys.meta_path.insert(0, Interrupt())\n"
            f"from {script.module} import {script.attr}\n"
            f"sys.exit({script.attr}())\n")
    env = os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.run([sys.executable, "-c", stub, "run", "flat"], capture_output=True, text=True, env=env,
                          timeout=LONG_S)
    assert proc.returncode == 130, (script.value, proc.stderr[-2000:])
    assert proc.stderr.strip() == "interrupted (Ctrl-C): nothing written", proc.stderr[-2000:]


def test_a_run_whose_batch_folder_was_removed_does_not_recreate_it(tmp_path):
    """A worker the parent cannot stop (a Dask cluster's) must not write after the clean-up."""
    from weaver_sandbox.studies import batch

    gone = tmp_path / ".X.partial-abc123"
    spec = batch.RunSpec("flat", ("duration_s=0.1",), out_dir="runs/a").placed(gone)
    with pytest.raises(batch.BatchGone, match="interrupted"):
        batch.execute_run(spec)
    assert os.listdir(tmp_path) == []


def test_the_watchdog_alone_ends_a_worker_whose_parent_was_killed(tmp_path):
    """The fallback where the kernel's parent-death signal is not there (not Linux, another thread spawned)."""
    worker = ("import sys, threading, time\n"
              "from weaver_sandbox.studies.batch.workers import _watch_parent\n"
              "threading.Thread(target=_watch_parent, args=(int(sys.argv[1]),), daemon=True).start()\n"
              "time.sleep(120)\n")
    parent = (f"import os, subprocess, sys, time\n"
              f"p = subprocess.Popen([sys.executable, '-c', {worker!r}, str(os.getpid())])\n"
              f"print(p.pid, flush=True)\n"
              f"time.sleep(120)\n")
    env = os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-c", parent], stdout=subprocess.PIPE, text=True, env=env)
    pid = int(proc.stdout.readline())
    try:
        assert wait_for(lambda: alive(pid), timeout_s=30)
        proc.kill()
        proc.wait()
        assert wait_for(lambda: not alive(pid), timeout_s=60), "the orphaned worker lived on"
    finally:
        if alive(pid):
            os.kill(pid, signal.SIGKILL)


CTRL_C_DURING_SPAWN = """
import multiprocessing, multiprocessing.util as util, os, signal, sys
from weaver_sandbox.studies.batch import workers

real_spawn = util.spawnv_passfds

def spawn_then_ctrl_c(*args, **kwargs):  # a Ctrl-C to the process group just after the worker's exec
    pid = real_spawn(*args, **kwargs)
    os.killpg(0, signal.SIGINT)
    return pid

pool = workers.WorkerPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                                  initializer=workers.init_worker, initargs=(os.getpid(), {}))
util.spawnv_passfds = spawn_then_ctrl_c  # after the pool's resource tracker started: the worker's spawn
try:
    pool.submit(os.getpid)
    print("lost", flush=True)
except KeyboardInterrupt:
    util.spawnv_passfds = real_spawn
    procs = list(pool._processes.values())
    worker_pid = pool.submit(os.getpid).result(timeout=120)
    print("raised", len(procs), worker_pid == procs[0].pid, flush=True)
    pool.shutdown(wait=True)
    print("exitcode", procs[0].exitcode, flush=True)
"""


def test_a_ctrl_c_while_a_worker_is_spawned_is_raised_after_the_spawn_not_lost(tmp_path):
    """Before: the parent ignored SIGINT while it spawned a worker, and a Ctrl-C in those milliseconds
    was dropped ("lost"). Now it comes out of ``submit`` once the worker is the pool's; the worker,
    which got the same Ctrl-C in its start-up, starts, runs work and ends normally."""
    env = os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.run([sys.executable, "-c", CTRL_C_DURING_SPAWN], capture_output=True, text=True, env=env,
                          timeout=LONG_S, start_new_session=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["raised", "1", "True", "exitcode", "0"], proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr


def test_sigint_deferred_holds_a_ctrl_c_to_the_end_of_the_block_and_puts_everything_back():
    from weaver_sandbox.studies.batch.workers import sigint_deferred

    script = ("import os, signal\n"
              "from weaver_sandbox.studies.batch.workers import sigint_deferred\n"
              "try:\n"
              "    with sigint_deferred():\n"
              "        os.kill(os.getpid(), signal.SIGINT)\n"
              "        print('held', flush=True)\n"
              "    print('lost', flush=True)\n"
              "except KeyboardInterrupt:\n"
              "    print('raised', flush=True)\n"
              "print(signal.getsignal(signal.SIGINT) is signal.default_int_handler,\n"
              "      signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []))\n")
    env = os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=LONG_S)
    assert proc.stdout.split() == ["held", "raised", "True", "False"], proc.stdout + proc.stderr
    before = signal.getsignal(signal.SIGINT), signal.pthread_sigmask(signal.SIG_BLOCK, [])
    with sigint_deferred():  # no Ctrl-C: nothing raised, handler and mask as they were
        pass
    assert (signal.getsignal(signal.SIGINT), signal.pthread_sigmask(signal.SIG_BLOCK, [])) == before
