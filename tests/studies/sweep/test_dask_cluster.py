"""A sweep on a Dask cluster started as a user starts one: ``dask scheduler`` and ``dask worker`` processes on
this machine (free localhost ports, no dashboard), ``weaver sweep --scheduler tcp://...``; the per-run
results equal those of local workers. The processes are ended on every exit path (each in a process group
of its own, ended whole)."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.studies import sweep as sw

from support.paths import REPO_ROOT

distributed = pytest.importorskip("dask.distributed")

#: Two short runs: enough to put work on both workers, short enough for a loaded 2-core machine.
TINY = {"base": "flat", "set": ["duration_s=0.5"], "grid": {"gait.step_height_m": [0.04, 0.05]}, "seeds": 1,
        "root_seed": 5, "metrics": ["cot", "distance_m"]}
START_TIMEOUT_S = 60.0


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(args: list[str], log: Path) -> subprocess.Popen:
    """``python -m dask ARGS`` in a process group of its own, output to ``log``; the repository importable."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(REPO_ROOT), os.environ.get("PYTHONPATH")])))
    with log.open("wb") as out:
        return subprocess.Popen([sys.executable, "-m", "dask", *args], stdout=out, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, env=env, start_new_session=True)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _stop(proc: subprocess.Popen) -> None:
    """SIGTERM to the process group (nanny, workers, their helpers), SIGKILL to what is left after 10 s."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        if not _group_alive(proc.pid):
            break
        os.killpg(proc.pid, sig)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and (proc.poll() is None or _group_alive(proc.pid)):
            time.sleep(0.1)
    proc.wait(timeout=10.0)


@pytest.fixture
def cluster(tmp_path):
    """A scheduler and one worker process with two single-threaded workers; yields the scheduler address."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = []
    try:
        procs.append(_start(["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard",
                             "--idle-timeout", "300"], tmp_path / "scheduler.log"))
        procs.append(_start(["worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
                             "--death-timeout", "60", "--local-directory", str(tmp_path / "dask-worker")],
                            tmp_path / "worker.log"))
        try:
            with distributed.Client(address, timeout=START_TIMEOUT_S) as client:
                client.wait_for_workers(2, timeout=START_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:  # say why: the processes' own last lines
            logs = "\n".join(f"{p.name}: {p.read_text()[-2000:]}" for p in sorted(tmp_path.glob("*.log")))
            pytest.fail(f"the Dask cluster did not start: {exc}\n{logs}")
        yield address
    finally:
        for proc in reversed(procs):
            _stop(proc)


def _records(out: Path) -> dict:
    return {p.stem: sw.comparable(json.loads(p.read_text())) for p in sorted((out / "runs").glob("*.json"))}


@pytest.mark.slow
def test_sweep_on_a_cluster_started_by_hand_equals_local_workers(tmp_path, cluster):
    design = tmp_path / "tiny.yaml"
    design.write_text(yaml.safe_dump(TINY))
    t0 = time.monotonic()
    res = CliRunner().invoke(main, ["sweep", str(design), "--out", str(tmp_path / "dask"), "--scheduler", cluster,
                                    "--no-plots"])
    assert res.exit_code == 0, res.output
    assert "running on" in res.output and "2 run now" in res.output
    local = sw.run_sweep(sw.load_sweep(design), tmp_path / "local", workers=1, plots=False)
    assert local.complete and local.ran == 2
    on_cluster, ref = _records(tmp_path / "dask"), _records(tmp_path / "local")
    assert len(ref) == 2 and all(r["status"] == "completed" for r in ref.values())
    assert on_cluster == ref
    pids = {json.loads(p.read_text())["pid"] for p in (tmp_path / "dask" / "runs").glob("*.json")}
    assert os.getpid() not in pids  # the runs ran in the cluster's worker processes
    assert time.monotonic() - t0 < 600  # a bound, not a timing assertion: a hung cluster fails here


@pytest.mark.parametrize("address", ["notaurl", "tcp://host-without-port"])
def test_a_scheduler_that_is_not_an_address_is_one_line_and_exit_2(tmp_path, address):
    """Before: distributed's ValueError ('missing port number in address') as a traceback."""
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["compare", "flat", "--duration", "0.5", "--runs", "1", "--no-plots",
                                    "--scheduler", address, "--out", str(out)])
    lines = [line for line in res.output.splitlines() if line.startswith("Error")]
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output
    assert len(lines) == 1 and "not a scheduler address" in lines[0], res.output
    assert not out.exists()
