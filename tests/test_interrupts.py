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


@pytest.mark.parametrize("sig,status,word", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")])
def test_signal_to_a_busy_compare_stops_workers_then_cleans(tmp_path, command, sig, status, word):
    parent = results_parent(tmp_path)
    cmd = command(*compare_args(parent / "X"))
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


# ------------------------------------------------------------------------------ corrupt and half-written files

SMALL = {"name": "small", "base": "flat", "set": ["duration_s=0.5"], "grid": {"command.forward_mps": [0.02, 0.04]},
         "metrics": ["cot", "distance_m"]}


def small_sweep(tmp_path):
    from weaver_sandbox.studies import sweep as sw

    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(SMALL))
    return sw.load_sweep(path)


def ended_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


@pytest.mark.parametrize("damage", ["{\"run_id\": \"", "[1, 2]", "{}", "garbage", "METRICS_NOT_A_MAPPING"])
def test_a_corrupt_run_file_is_reported_in_one_line_and_run_again(tmp_path, damage):
    """Before: a record whose metrics were not a mapping counted as done and broke aggregation on every
    rerun; truncated ones ran again silently."""
    from weaver_sandbox.studies import sweep as sw

    s = small_sweep(tmp_path)
    out = tmp_path / "out"
    assert sw.run_sweep(s, out, workers=1, plots=False).complete
    victim = sorted((out / "runs").glob("*.json"))[0]
    if damage == "METRICS_NOT_A_MAPPING":
        damage = victim.read_text().replace('"metrics": {', '"metrics": "x", "was": {')
    victim.write_text(damage)
    lines = []
    again = sw.run_sweep(s, out, workers=1, plots=False, report=lines.append)
    assert again.complete and (again.ran, again.skipped) == (1, 1)
    assert len(lines) == 1 and victim.name in lines[0] and "run again" in lines[0], lines
    assert isinstance(sw.load_records(s, out)[victim.stem]["metrics"], dict)


def test_half_written_files_of_a_killed_sweep_are_removed_on_the_next_run(tmp_path):
    from weaver_sandbox.studies import sweep as sw

    s = small_sweep(tmp_path)
    out = tmp_path / "out"
    sw.run_sweep(s, out, workers=1, plots=False, stop_after=1)
    leftovers = [out / ".sweep.csv.abc123.tmp", out / "runs" / ".0123abcd.json.xyz789.tmp"]
    for p in leftovers:
        p.write_text("half")
    (out / outdir.OWNER).write_text(json_dump(outdir.owner_record() | {"pid": ended_pid()}))
    lines = []
    assert sw.run_sweep(s, out, workers=1, plots=False, report=lines.append).complete
    assert not any(p.exists() for p in leftovers) and not (out / outdir.OWNER).exists()
    assert len(lines) == 1 and lines[0].startswith("removed 2 half-written"), lines


def test_a_sweep_folder_held_by_a_live_weaver_is_refused(tmp_path):
    from click.testing import CliRunner

    from weaver_sandbox.cli import main

    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        owner = outdir.owner_record() | {"pid": holder.pid, "start_ticks": outdir.start_ticks(holder.pid)}
        (out / outdir.OWNER).write_text(json_dump(owner))
        path = tmp_path / "small.yaml"
        path.write_text(yaml.safe_dump(SMALL))
        res = CliRunner().invoke(main, ["sweep", str(path), "--workers", "1", "--out", str(out)])
    finally:
        holder.kill()
        holder.wait()
    assert res.exit_code == 2 and f"being written by weaver pid {holder.pid}" in res.output, res.output
    assert len(res.output.strip().splitlines()) == 1


def json_dump(data) -> str:
    import json

    return json.dumps(data)


# ------------------------------------------------------------------------------ a replace cut short by SIGKILL


def dead_owner(folder: Path) -> None:
    (folder / outdir.OWNER).write_text(json_dump(outdir.owner_record() | {"pid": ended_pid()}))


def earlier_result(folder: Path) -> None:
    folder.mkdir(parents=True)
    (folder / "metrics.json").write_text("{}")
    (folder / outdir.MARKER).write_text(json_dump(outdir.marker_record(folder)))


def test_killed_between_the_two_renames_puts_the_earlier_result_back(tmp_path):
    """Before: the earlier result sat in .X.old-* (no X at all) and was only ever reported."""
    old = tmp_path / ".X.old-abc123"
    old.mkdir()
    dead_owner(old)
    earlier_result(old / "X")
    notes = outdir.clean_stale_partials(tmp_path)
    assert len(notes) == 1 and notes[0].startswith(f"restored {tmp_path / 'X'}"), notes
    assert os.listdir(tmp_path) == ["X"] and (tmp_path / "X" / "metrics.json").exists()


def test_killed_after_the_replace_removes_the_set_aside_earlier_result(tmp_path):
    old = tmp_path / ".X.old-abc123"
    old.mkdir()
    dead_owner(old)
    earlier_result(old / "X")
    earlier_result(tmp_path / "X")  # the new result is in place
    notes = outdir.clean_stale_partials(tmp_path)
    assert len(notes) == 1 and notes[0].startswith("removed"), notes
    assert os.listdir(tmp_path) == ["X"]


@pytest.mark.parametrize("kind", ["partial", "old"])
def test_an_empty_folder_left_before_its_owner_record_is_removed(tmp_path, kind):
    (tmp_path / f".X.{kind}-abc123").mkdir()
    notes = outdir.clean_stale_partials(tmp_path)
    assert len(notes) == 1 and notes[0].startswith("removed") and os.listdir(tmp_path) == []


def test_a_complete_result_whose_rename_was_cut_short_is_kept_and_named(tmp_path):
    stage = tmp_path / ".X.partial-abc123"
    earlier_result(stage)
    notes = outdir.clean_stale_partials(tmp_path)
    assert len(notes) == 1 and notes[0].startswith("kept") and "complete result" in notes[0] and stage.exists()


def test_replacing_an_earlier_result_leaves_only_the_new_one(tmp_path):
    from weaver_sandbox.io.results import staged_directory

    earlier_result(tmp_path / "X")
    with staged_directory(tmp_path / "X") as stage:
        (stage / "new.txt").write_text("new")
    assert os.listdir(tmp_path) == ["X"] and (tmp_path / "X" / "new.txt").exists()
    assert not (tmp_path / "X" / "metrics.json").exists()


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
