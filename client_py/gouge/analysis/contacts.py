"""The contacts of a snapshot: which grains touch and how hard (for the
picture of the layer)."""
from __future__ import annotations

import numpy as np


def contact_pairs(snap: dict, k_n: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Touching pairs (i, j) of a snapshot and their elastic normal force
    k_n·overlap [E·d̄²] (k_n [E·d̄]; the dashpot part is left out), found from
    the positions and radii with periodic x. Wall–wall pairs are dropped.
    A snapshot from the server carries the pairs with their full normal force
    (elastic + dashpot); those are used when present."""
    if "contact_i" in snap and len(snap["contact_i"]):
        return (np.asarray(snap["contact_i"]), np.asarray(snap["contact_j"]),
                np.asarray(snap["contact_normal_force"], float))
    from scipy.spatial import cKDTree  # the [analysis] extra; only for old snapshots

    x, z, r = (np.asarray(snap[k], float) for k in ("x", "z", "radius"))
    length = float(snap["box_length"])
    zz = z - z.min()
    tree = cKDTree(np.column_stack([np.mod(x, length), zz]),
                   boxsize=[length, zz.max() + 10.0 * r.max() + 1.0])
    pairs = tree.query_pairs(2.0 * float(r.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dx = x[j] - x[i]
    dx -= length * np.round(dx / length)
    overlap = r[i] + r[j] - np.hypot(dx, z[j] - z[i])
    kind = np.asarray(snap["kind"])
    keep = (overlap > 0) & ((kind[i] == 0) | (kind[j] == 0))
    return i[keep], j[keep], k_n * overlap[keep]
