"""Real-time requests of a control computer (hardware/realtime.py): each is applied or refused by the OS
and says which in one line; a refusal never stops the run; bad --cpus / --rt-priority values are one
line and exit 2. The OS calls are fakes: the test process's own scheduling is never changed."""

from __future__ import annotations

import errno
from types import SimpleNamespace

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.hardware.realtime import MCL_CURRENT, MCL_FUTURE, RealtimeRequest, apply_realtime, parse_cpus


def fake_os(refuse: bool):
    calls = []

    def setscheduler(pid, policy, param):
        calls.append(("sched", pid, policy, param.sched_priority))
        if refuse:
            raise PermissionError(errno.EPERM, "Operation not permitted")

    def setaffinity(pid, cpus):
        calls.append(("affinity", pid, sorted(cpus)))
        if refuse:
            raise OSError(errno.EINVAL, "Invalid argument")

    fake = SimpleNamespace(SCHED_FIFO=1, sched_param=lambda p: SimpleNamespace(sched_priority=p),
                           sched_setscheduler=setscheduler, sched_setaffinity=setaffinity)
    return fake, calls


def test_granted_requests_are_applied_and_said():
    fake, calls = fake_os(refuse=False)
    flags: list[int] = []

    def mlockall(f: int) -> int:
        flags.append(f)
        return 0

    lines = apply_realtime(RealtimeRequest(50, (1,), True), os_module=fake, find_mlockall=lambda: mlockall)
    assert calls == [("sched", 0, 1, 50), ("affinity", 0, [1])] and flags == [MCL_CURRENT | MCL_FUTURE]
    assert lines == ["real-time: SCHED_FIFO priority 50", "real-time: running on CPU 1",
                     "real-time: memory locked (mlockall current and future pages)"]


def test_refusals_say_why_and_what_the_run_does_instead():
    fake, _ = fake_os(refuse=True)
    lines = apply_realtime(RealtimeRequest(80, (0, 1), True), os_module=fake,
                           find_mlockall=lambda: lambda f: errno.ENOMEM)
    assert lines[0] == ("real-time: SCHED_FIFO priority 80 refused by the OS (Operation not permitted); "
                        "the loop runs at normal priority")
    assert lines[1] == "real-time: CPUs 0,1 refused by the OS (Invalid argument); running on any CPU"
    assert lines[2].startswith("real-time: locking memory (mlockall) refused by the OS (Cannot allocate memory)")


def test_an_os_without_the_calls_says_so_and_nothing_requested_says_nothing():
    lines = apply_realtime(RealtimeRequest(10, (0,), True), os_module=SimpleNamespace(), find_mlockall=lambda: None)
    assert all("not available on this OS" in line for line in lines) and len(lines) == 3
    assert apply_realtime(RealtimeRequest()) == [] and RealtimeRequest().empty


@pytest.mark.parametrize(("text", "expected"), [("1", (1,)), ("0,2-3", (0, 2, 3)), (" 3 , 1 ", (1, 3))])
def test_parse_cpus(text, expected):
    assert parse_cpus(text, range(4)) == expected


@pytest.mark.parametrize("text", ["", "a", "1-", "-1", "7", "0,9"])
def test_parse_cpus_refuses_what_is_not_a_usable_cpu(text):
    with pytest.raises(InputError) as err:
        parse_cpus(text, range(4))
    assert err.value.key == "--cpus"


@pytest.mark.parametrize(("args", "words"), [(["--cpus", "999"], "--cpus"), (["--cpus", "x"], "--cpus"),
                                             (["--rt-priority", "0"], "--rt-priority"),
                                             (["--rt-priority", "100"], "--rt-priority")])
def test_bad_realtime_options_are_one_line_and_exit_2_before_any_port_is_opened(args, words):
    res = CliRunner().invoke(main, ["hardware", "run", "--controller", "impedance", "--port", "/nonexistent", *args])
    assert res.exit_code == 2 and words in res.output, res.output
    assert len([ln for ln in res.output.splitlines() if ln.strip()]) <= 3  # click's usage lines + one error line
