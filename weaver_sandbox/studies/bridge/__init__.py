"""The bridge from the linear analysis of eq. (20) to the simulator (``weaver analyze bridge``).

* :mod:`.bench` -- the standing robot of ``scenarios/impedance_bench.yaml``, a payload load step, the record;
* :mod:`.response` -- its signals (commanded dz, FK-measured foot rise, body drop), the analytic
  prediction of :class:`weaver_sandbox.core.impedance_model.ImpedanceModel`, step-response figures;
* :mod:`.lumped` -- the body on six servo-compliant legs running the same impedance code;
* :mod:`.compare` -- sim vs analytic vs lumped model and the causes in numbers (JSON-ready, SI units);
* :mod:`.text` -- the terminal summary (the plot: :mod:`weaver_sandbox.viz.bridge`).

Why the bench is built so: D-019; what it shows under the identified gearbox
friction (a step inside the friction margin is held): D-081 (docs/design/impedance.md).
"""
