"""Linear analysis (python-control) of the virtual impedance of eq. (20), by topic.

* :mod:`.second_order` -- closed-form step/frequency figures of w0^2 / (s^2 + 2 D w0 s + w0^2);
* :mod:`.continuous` -- the impedance as a real-time LTI system G(s) = dz / F_z = -1 / (m s^2 + b s + c);
* :mod:`.discretisation` -- one RK4 step (or ZOH) per control tick: poles, stability, distortion;
* :mod:`.contact_loop` -- the leg on a contact spring with a delayed force estimate;
* :mod:`.summary` -- gait harmonics, the omega0 x D grid and the whole ``weaver analyze impedance`` report;
* its matplotlib figures are in :mod:`weaver_sandbox.viz.analysis` (the numpy core draws nothing).

The impedance itself is :class:`weaver_sandbox.core.impedance_model.ImpedanceModel`; all times and
frequencies here are real (wall-clock) ones. Sign: F_z is the ground's force on the foot along z2
(down), a load step is F_z = -load and gives dz > 0 (the leg yields). Background: D-017 (docs/design/impedance.md).
"""
