"""Start-up and shutdown wait for a late status packet (Bus.patient's packet timeout floor), the run
does not: a host that starves the emulator must not make a healthy servo look missing."""

import pytest

from weaver_sandbox.hardware.emulator.faults import Fault, FaultKind
from weaver_sandbox.hardware.robot import DynamixelRobot
from weaver_sandbox.hardware.safety import CommunicationLost

from support.rig import rig, run_until_stop

pytestmark = pytest.mark.realtime  # paced by the wall clock (select with -m realtime)


def test_start_up_waits_for_a_late_servo_that_the_run_would_not_wait_for():
    """A servo answering 30 ms late (as an emulator starved by a loaded host does) is beyond the run's
    packet timeout (2 x 8 ms latency + 2 ms) but not start-up's 100 ms floor: the start succeeds, the
    run then stops on the lost servo as it must."""
    with rig() as (emu, cfg):
        emu.inject(Fault(FaultKind.SLOW, 35, 30.0))
        with DynamixelRobot(cfg) as robot, pytest.raises(CommunicationLost, match="id 35"):
            run_until_stop(robot)
