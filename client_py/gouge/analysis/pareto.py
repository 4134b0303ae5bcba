"""The Pareto front of settings priced by speed and error: the ones no other
setting beats in both."""
from __future__ import annotations

import math
from typing import List, Sequence


def pareto_front(points: Sequence[tuple[float, float]]) -> List[int]:
    """Indices of the points (cost as speed, error) no other point beats in
    both: at least as fast and at least as accurate, better in one."""
    front = []
    for i, (si, ei) in enumerate(points):
        if not (math.isfinite(si) and math.isfinite(ei)):
            continue
        dominated = any(sj >= si and ej <= ei and (sj > si or ej < ei)
                        for j, (sj, ej) in enumerate(points) if j != i and math.isfinite(sj) and math.isfinite(ej))
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])
