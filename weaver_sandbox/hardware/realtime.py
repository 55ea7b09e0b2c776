"""Operating-system settings a control computer may ask for before the servo loop: a real-time
scheduling priority (SCHED_FIFO), the CPUs the process may run on, and memory locked into RAM (no page
faults mid-tick). Each is optional; each request is applied or refused by the OS, and each says which in
one line -- a refusal does not stop the run (the loop's timing line then shows what it cost).

Linux only (``os.sched_setscheduler``, ``os.sched_setaffinity``, ``mlockall`` from the C library); elsewhere
every request is reported as not available. SCHED_FIFO needs CAP_SYS_NICE (or an rtprio limit, ``ulimit
-r``), mlockall CAP_IPC_LOCK or a large enough ``ulimit -l``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from weaver_sandbox.core.errors import InputError

#: SCHED_FIFO priorities Linux accepts (sched_get_priority_min/max for SCHED_FIFO).
PRIORITY_RANGE = (1, 99)
#: mlockall flags: the pages mapped now and every page mapped later (sys/mman.h).
MCL_CURRENT, MCL_FUTURE = 1, 2


@dataclass(frozen=True)
class RealtimeRequest:
    """What to ask the OS for: SCHED_FIFO ``priority`` (1-99, None: leave the scheduler alone), the
    ``cpus`` to run on (None: leave the affinity alone), ``lock_memory`` (mlockall)."""

    priority: int | None = None
    cpus: tuple[int, ...] | None = None
    lock_memory: bool = False

    @property
    def empty(self) -> bool:
        return self.priority is None and self.cpus is None and not self.lock_memory


def apply_realtime(request: RealtimeRequest, *, os_module=os,
                   find_mlockall: Callable[[], Callable[[int], int] | None] | None = None) -> list[str]:
    """Apply ``request`` to this process; one line per requested setting saying what the OS did.
    ``os_module`` and ``find_mlockall`` (-> ``mlockall(flags) -> errno`` or None) are the OS calls; tests
    pass fakes. The default finds mlockall in the C library."""
    lines = []
    if request.priority is not None:
        lines.append(_priority(request.priority, os_module))
    if request.cpus is not None:
        lines.append(_affinity(request.cpus, os_module))
    if request.lock_memory:
        lines.append(_lock_memory((find_mlockall or _libc_mlockall)()))
    return lines


def _refused(what: str, exc: OSError, consequence: str) -> str:
    reason = exc.strerror or type(exc).__name__
    return f"real-time: {what} refused by the OS ({reason}); {consequence}"


def _priority(priority: int, os_module) -> str:
    if not hasattr(os_module, "sched_setscheduler"):
        return "real-time: SCHED_FIFO not available on this OS; the loop runs at normal priority"
    try:
        os_module.sched_setscheduler(0, os_module.SCHED_FIFO, os_module.sched_param(priority))
    except OSError as exc:  # EPERM without CAP_SYS_NICE / rtprio limit, EINVAL out of range
        return _refused(f"SCHED_FIFO priority {priority}", exc, "the loop runs at normal priority")
    return f"real-time: SCHED_FIFO priority {priority}"


def _affinity(cpus: Sequence[int], os_module) -> str:
    shown = ",".join(str(c) for c in cpus)
    if not hasattr(os_module, "sched_setaffinity"):
        return f"real-time: CPU affinity not available on this OS; running on any CPU (asked {shown})"
    try:
        os_module.sched_setaffinity(0, set(cpus))
    except OSError as exc:  # EINVAL: none of the CPUs is online or allowed (cgroup cpuset)
        return _refused(f"CPUs {shown}", exc, "running on any CPU")
    return f"real-time: running on CPU {shown}"


def _lock_memory(mlockall: Callable[[int], int] | None) -> str:
    if mlockall is None:
        return "real-time: mlockall not available on this OS; memory may be paged out"
    err = mlockall(MCL_CURRENT | MCL_FUTURE)
    if err:
        return _refused("locking memory (mlockall)", OSError(err, os.strerror(err)), "memory may be paged out")
    return "real-time: memory locked (mlockall current and future pages)"


def _libc_mlockall() -> Callable[[int], int] | None:
    """``mlockall(flags) -> errno`` (0 on success) from the C library, or None where there is none."""
    name = ctypes.util.find_library("c")
    if name is None:
        return None
    try:
        libc = ctypes.CDLL(name, use_errno=True)
        call = libc.mlockall
    except (OSError, AttributeError):  # no C library to load, or one without mlockall (not POSIX)
        return None

    def mlockall(flags: int) -> int:
        return 0 if call(flags) == 0 else ctypes.get_errno()

    return mlockall


def parse_cpus(text: str, available: Sequence[int]) -> tuple[int, ...]:
    """``"0,2-3"`` -> (0, 2, 3); every CPU must be one this process may use (``available``).
    Raises :class:`InputError` (key ``--cpus``) naming the first problem."""
    cpus: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        lo, sep, hi = part.partition("-")
        if not lo.isdigit() or (sep and not hi.isdigit()):
            raise InputError(f"{part!r} is not a CPU number or a range such as 2-3", key="--cpus")
        cpus.extend(range(int(lo), int(hi) + 1) if sep else [int(lo)])
    unknown = sorted(set(cpus) - set(available))
    if not cpus or unknown:
        raise InputError(f"CPU {unknown[0] if unknown else text!r} is not one this process may use "
                         f"(allowed: {','.join(str(c) for c in sorted(available))})", key="--cpus")
    return tuple(sorted(set(cpus)))
