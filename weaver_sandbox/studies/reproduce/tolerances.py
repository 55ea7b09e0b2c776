"""The tolerance of each check of the reproduction (issue 14); the verdict words: :mod:`.verdicts`.

A verdict is ``"yes"`` only where the paper's claim holds in direction and within the tolerance stated
here; the report and reproduce.json state each check's tolerance beside its verdict.
"""

from __future__ import annotations

#: Table IV (position, flat): power, velocity and CoT each within this fraction of the paper's mean.
TABLE_IV_REL_TOL = 0.25
#: Flat CoT ratio impedance + inclination / position: within this of the paper's 1.19 (and > 1).
FLAT_COT_RATIO_TOL = 0.1
#: Table V: the CoT reduction by impedance + inclination within this many percentage points of the paper's.
REDUCTION_TOL_PP = 20.0
#: Testbed S_roll / S_pitch and the CoT reduction in A: within this many percentage points of the paper's.
S_TOL_PP = 25.0
#: "Clearly higher" CoT of position control on the testbed: at least this ratio to impedance's.
CLEARLY_HIGHER_COT_RATIO = 1.2
