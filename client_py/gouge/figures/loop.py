"""All figures of one hysteresis loop, as PNG files: the loop, velocity
against P_inj (setup B), the porosity and Z loops, the transients with their
fits, the dilation before failure, the space–time sections and the layer."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from gouge.analysis.contacts import contact_pairs
from gouge.analysis.fits import fit_branch3
from gouge.analysis.loop import series_of, transient_fits, up_phase_series
from gouge.analysis.run_file import last_snapshot, space_time
from gouge.figures import plots
from gouge.records import BRANCH_SLIDING, field


def write_figures(records: Sequence[Any], results: dict, out: Path, settings: Any,
                  run_file: Path | None = None, snapshot: dict | None = None) -> list[str]:
    """All figures of a loop as PNG files in ``out``; returns the paths.
    The space–time section and the layer picture come from the run file
    (profiles, last snapshot) or ``snapshot`` (Client.snapshot()).
    ``settings``: the loop's LoopSettings (gouge.protocols.loop)."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    fit = None
    b3 = [r for r in records if int(field(r, "branch")) == BRANCH_SLIDING]
    if len(b3) >= 3:
        fit = fit_branch3(b3)
    setup = results.get("settings", {}).get("setup", settings.setup)
    paths.append(plots.hysteresis(records, out / "hysteresis.png", fit=fit,
                                    title=f"setup {setup}: mu vs V"))
    if setup.upper() == "B":
        paths.append(plots.velocity_vs_pinj(records, out / "velocity_vs_pinj.png"))
    paths.append(plots.state_loops(records, out / "porosity_z_loops.png"))
    fits = transient_fits(records, settings)
    if fits:
        ser = []
        for _, r, f, _ in fits:
            s = series_of(r)
            keep = s["time"] >= f.t_start  # the fit holds from its start only
            ser.append((s["time"][keep], s["velocity"][keep]))
        paths.append(plots.transients(ser, out / "transients.png", fits=[f for _, _, f, _ in fits],
                                        labels=[label for label, *_ in fits]))
    up = up_phase_series(records)
    if up:
        fail = results.get("failure", {})
        ev = [{"onset": e["onset_t0"]} for e in fail.get("slip_events_before_failure", [])]
        paths.append(plots.dilation_before_failure(
            up["time"], up["dilation"] - up["dilation"][0], up["velocity"],
            out / "dilation_before_failure.png", t_failure=fail.get("failure_onset_t0"),
            events=ev))
    st = space_time(run_file) if run_file is not None and run_file.exists() else None
    if st is not None:
        paths.append(plots.space_time(*st[:3], out / "space_time.png", pressure=st[3]))
        # Through the whole delay: from the start of the failure step (or
        # 4000 t0 before the onset, whichever is earlier) to 2000 t0 after it.
        fail = results.get("failure", {})
        onset, step_start = fail.get("failure_onset_t0"), fail.get("failure_step_start_t0")
        begin = min(onset - 4000.0, step_start - 500.0) if onset and step_start else (onset or 0.0) - 4000.0
        near = (st[0] >= begin) & (st[0] <= onset + 2000.0) if onset else None
        if near is not None and np.count_nonzero(near) > 2:
            paths.append(plots.space_time(
                st[0][near], st[1], st[2][:, near], out / "space_time_failure.png",
                pressure=None if st[3] is None else st[3][:, near]))
    snap = snapshot or (last_snapshot(run_file) if run_file is not None and run_file.exists() else None)
    if snap is not None:
        i, j, f = contact_pairs(snap)
        paths.append(plots.layer(snap["x"], snap["z"], snap["radius"], snap["vx"],
                                   out / "layer.png", i=i, j=j, force=f,
                                   box_length=float(snap["box_length"])))
    return paths
