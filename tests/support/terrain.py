"""Terrain probes: what a PyBullet world built from a terrain really holds, to compare with ``height_at``."""

from __future__ import annotations

import numpy as np


def ray_heights(client, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """World z (m) of the first hit straight down at each (x, y) (m); nan where nothing is hit."""
    out = []
    for k in range(0, len(x), 1000):
        xs, ys = x[k:k + 1000], y[k:k + 1000]
        hits = client.rayTestBatch([[a, b, 10.0] for a, b in zip(xs, ys, strict=True)],
                                   [[a, b, -1.0] for a, b in zip(xs, ys, strict=True)])
        out.extend(h[3][2] if h[0] >= 0 else np.nan for h in hits)
    return np.array(out)
