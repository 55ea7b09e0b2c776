"""The facts of the Dynamixel MX-64 / MX-106 servos (Protocol 2.0 firmware), each in one place with its source.

* :mod:`.units` -- control-table units: encoder ticks, current, velocity, voltage, PWM and gain scales
  (ROBOTIS e-manual, MX-64(2.0) / MX-106(2.0) control table).
* :mod:`.control_table` -- the control-table addresses and sizes (:class:`~.control_table.Addr`).
* :mod:`.datasheet` -- the datasheet of each servo type (:class:`~.datasheet.ServoSpec`, ``SERVOS``).
* :mod:`.identified` -- THE identified parameter set per servo type (motor, friction, thermal;
  ``IDENTIFIED``): the one set the URDF, the servo model, the emulator and the adapter read.

Pure data, numpy only; the paper's own numbers live in :mod:`weaver_sandbox.core.paper`.
"""
