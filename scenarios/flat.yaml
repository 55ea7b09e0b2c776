name: flat
description: "Flat carpet floor, tripod gait at 0.1 m/s with position control (the paper's flat-terrain experiment, table IV)."
# A scenario file states only what differs from the defaults (docs/scenario-keys.md); a results
# folder holds the resolved scenario, every key written out.
