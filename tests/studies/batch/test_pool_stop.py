"""Stopping a process pool after an interruption prints nothing of its own.

Before: when the pool's workers had died while some of its futures were already cancelled (a SIGTERM
to ``weaver reproduce --workers 2``: the runs not yet started are cancelled, the workers terminated),
the pool's manager thread printed an ``InvalidStateError: CANCELLED`` traceback (CPython gh-107219,
Python < 3.12) under the command's one-line "terminated" message: seen once in a full suite run. The
losing order is forced here, in a fresh process (pytest would catch the thread's exception itself).
"""

import concurrent.futures as cf
import os
import subprocess
import sys
import time

from weaver_sandbox.studies.batch.pool import stop_pool

RACE = """
import concurrent.futures as cf, time
from weaver_sandbox.studies.batch.pool import stop_pool
if __name__ == "__main__":
    pool = cf.ProcessPoolExecutor(1)
    futures = [pool.submit(time.sleep, 8) for _ in range(6)]  # 1 running, 2 queued, 3 pending
    deadline = time.monotonic() + 60
    while not futures[2].running() and time.monotonic() < deadline:  # the call queue is full
        time.sleep(0.01)
    for future in futures:
        future.cancel()
    real_shutdown, workers = pool.shutdown, list(pool._processes.values())

    def late_shutdown(**kwargs):  # the order that loses the race: the manager sees the dead workers first
        for proc in workers:
            proc.join()
        time.sleep(0.3)
        real_shutdown(**kwargs)

    pool.shutdown = late_shutdown
    stop_pool(pool, interrupted=True)
"""


def test_workers_dead_before_the_stop_with_cancelled_futures_print_no_traceback(tmp_path):
    script = tmp_path / "race.py"
    script.write_text(RACE, encoding="utf-8")
    env = os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr and "InvalidStateError" not in proc.stderr, proc.stderr[-2000:]


def test_an_uninterrupted_stop_waits_for_the_runs_in_flight():
    pool = cf.ProcessPoolExecutor(1)
    future = pool.submit(time.sleep, 0.2)
    stop_pool(pool)
    assert future.done() and future.exception() is None
