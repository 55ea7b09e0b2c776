"""Torque off on every servo, on every exit path, and a report of what the servos confirmed.

:func:`torque_off` is what :meth:`~weaver_sandbox.hardware.robot.DynamixelRobot.close` runs after
an exception, a lost port, a signal, an expired watchdog or a guard trip: a sync write of Torque
Enable 0, one sync read to confirm it, then a verified WRITE to each servo that did not confirm.
If the port itself is gone (USB adapter unplugged, emulator killed) it tries to open the port once
more -- an adapter that re-enumerates under the same name gets its torque-off -- and otherwise
reports every servo unconfirmed. It never raises. :func:`rearm_watchdog` clears an expired bus
watchdog (write 0, then the period: e-manual, Bus Watchdog(98)) so that goals are accepted again.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field

from weaver_sandbox.hardware.bus import Bus, PortLost
from weaver_sandbox.hardware.joints import JointMap
from weaver_sandbox.hardware.protocol import Addr
from weaver_sandbox.hardware.safety import HardwareStop

log = logging.getLogger(__name__)

#: Retries per exchange while switching torque off (not time-critical; a lost reply must not leave a servo on).
SHUTDOWN_RETRIES = 3


@dataclass(frozen=True)
class TorqueOffReport:
    """Which servos confirmed Torque Enable = 0 (read back or acknowledged), which did not, and why not."""

    confirmed: list[int] = field(default_factory=list)
    unconfirmed: list[int] = field(default_factory=list)
    reason: str = ""

    @property
    def complete(self) -> bool:
        return not self.unconfirmed

    def summary(self) -> str:
        n = len(self.confirmed) + len(self.unconfirmed)
        if self.complete:
            return f"torque off confirmed by all {n} servos"
        why = f" ({self.reason})" if self.reason else ""
        return (f"torque off NOT confirmed by {len(self.unconfirmed)} of {n} servos{why}: ids {self.unconfirmed}; "
                "support the robot and check the power")


def torque_off(bus: Bus, joints: JointMap, reopen: Callable[[], Bus | None]) -> tuple[TorqueOffReport, Bus | None]:
    """Torque off on every servo (best effort, never raises): the report and the bus to close (maybe reopened)."""
    ids = list(joints.ids)
    if bus.lost is not None:
        reason = f"port lost: {bus.lost}"
        bus.close()
        reopened = reopen()
        if reopened is None:
            return TorqueOffReport([], ids, reason + "; reopening failed"), None
        bus = reopened
    confirmed: list[int] = []
    reason = ""
    try:
        bus.port.is_using = False
        with bus.patient(SHUTDOWN_RETRIES):
            bus.sync_write(Addr.TORQUE_ENABLE, 1, ids, [0] * len(ids))
            values = bus.sync_read(Addr.TORQUE_ENABLE, 1, ids) or {}
            confirmed += [i for i in ids if values.get(i) == 0]
            for dxl_id in [i for i in ids if i not in confirmed]:
                if bus.write(dxl_id, Addr.TORQUE_ENABLE, bytes([0])):
                    confirmed.append(dxl_id)
    except (PortLost, HardwareStop) as exc:
        reason = str(exc)
    unconfirmed = [i for i in ids if i not in confirmed]
    for dxl_id in unconfirmed:
        log.error("could not confirm torque off on %s", joints.label(dxl_id))
    reason = reason or ("no confirmation" if unconfirmed else "")
    return TorqueOffReport(sorted(confirmed), unconfirmed, reason), bus


def rearm_watchdog(bus: Bus, joints: JointMap, units: int) -> bool:
    """Clear an expired Bus Watchdog (write 0) and set it to ``units`` x 20 ms again; False if a write failed."""
    ids = joints.ids
    return bus.sync_write(Addr.BUS_WATCHDOG, 1, ids, [0] * len(ids)) and \
        bus.sync_write(Addr.BUS_WATCHDOG, 1, ids, [units] * len(ids))
