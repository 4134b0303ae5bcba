"""The plots of one experiment (matplotlib, Agg backend, PNG files).

Every function takes numpy arrays or per-step records (see
:mod:`gouge.analysis`), writes one PNG of exactly ``figsize``·``dpi`` pixels
to ``path`` and returns the path. Axes carry nondimensional units: length d̄,
time t0, velocity d̄/t0, stress E.
"""

from __future__ import annotations

import os
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from gouge.analysis.fits import RateStrengtheningFit, TransientFit, loop_state  # noqa: E402
from gouge.analysis.slip_events import EventCatalogue  # noqa: E402
from gouge.records import field  # noqa: E402

BRANCH_COLOURS = {1: "tab:blue", 2: "tab:red", 3: "tab:green"}
BRANCH_LABELS = {1: "branch 1 (static)", 2: "branch 2 (failure)",
                 3: "branch 3 (sliding, way down)"}

MU_LABEL = "mu = tau/sigma_n' [-]"
V_LABEL = "V [d̄/t0]"
T_LABEL = "t [t0]"


def _figure(nrows: int = 1, ncols: int = 1, figsize=(6.0, 4.5), dpi: int = 100):
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, dpi=dpi, squeeze=False)
    return fig, axes


def _save(fig, path: str | os.PathLike) -> str:
    # No bbox_inches="tight": the PNG keeps exactly figsize·dpi pixels.
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)
    return os.fspath(path)


def _by_branch(ax, x: np.ndarray, y: np.ndarray, branch: np.ndarray) -> None:
    for b in (1, 2, 3):
        sel = branch == b
        if np.any(sel):
            ax.scatter(x[sel], y[sel], s=25, color=BRANCH_COLOURS[b], label=BRANCH_LABELS[b],
                       zorder=3)


def hysteresis(records: Sequence[Any], path, fit: RateStrengtheningFit | None = None,
               figsize=(6.0, 4.5), dpi: int = 100, title: str | None = None) -> str:
    """Hysteresis loop: mu [-] versus steady top-wall velocity V [d̄/t0], points
    coloured by branch, and the branch-3 fit mu = mu_k + lambda·V/h drawn as a
    line in V (using the mean thickness of the branch-3 steps)."""
    st = loop_state(records, keys=())
    fig, axes = _figure(figsize=figsize, dpi=dpi)
    ax = axes[0, 0]
    ax.plot(st["velocity"], st["mu"], color="0.7", lw=0.8, zorder=1)
    _by_branch(ax, st["velocity"], st["mu"], st["branch"])
    if fit is not None:
        b3 = [r for r in records if int(field(r, "branch")) == 3]
        hs = [field(r, "thickness") for r in b3]
        hs = [float(h) for h in hs if h is not None]
        v3 = np.array([float(field(r, "velocity")) for r in b3])
        if hs and v3.size:
            h = float(np.mean(hs))
            vv = np.linspace(0.0, float(np.nanmax(v3)) * 1.1, 50)
            ax.plot(vv, fit.predict(vv / h), "k--", lw=1.2,
                    label=f"fit: mu_k={fit.mu_kinetic:.4f}, lambda={fit.lam:.3g} t0")
    ax.set_xlabel(V_LABEL)
    ax.set_ylabel(MU_LABEL)
    if title:
        ax.set_title(title)
    ax.legend(fontsize=7)
    return _save(fig, path)


def velocity_vs_pinj(records: Sequence[Any], path, figsize=(6.0, 4.5), dpi: int = 100) -> str:
    """Steady velocity V [d̄/t0] versus injection pressure P_inj [E], by branch."""
    p = np.array([float(field(r, "p_inj", np.nan) or 0.0) for r in records])
    st = loop_state(records, keys=())
    fig, axes = _figure(figsize=figsize, dpi=dpi)
    ax = axes[0, 0]
    ax.plot(p, st["velocity"], color="0.7", lw=0.8, zorder=1)
    _by_branch(ax, p, st["velocity"], st["branch"])
    ax.set_xlabel("P_inj [E]")
    ax.set_ylabel(V_LABEL)
    ax.legend(fontsize=7)
    return _save(fig, path)


def state_loops(records: Sequence[Any], path, x: str = "mu", figsize=(10.0, 4.0),
                dpi: int = 100) -> str:
    """Porosity [-] and coordination number Z [-] along the loop versus ``x``
    ("mu" [-] or "load" [E]), one line per cycle, points coloured by branch."""
    st = loop_state(records)
    xlabel = MU_LABEL if x == "mu" else "load [E]"
    fig, axes = _figure(1, 2, figsize=figsize, dpi=dpi)
    for ax, key, label in ((axes[0, 0], "porosity", "porosity phi2 [-]"),
                           (axes[0, 1], "coordination", "Z [contacts/grain]")):
        for c in np.unique(st["cycle"]):
            sel = st["cycle"] == c
            ax.plot(st[x][sel], st[key][sel], lw=0.8, label=f"cycle {c}")
        _by_branch(ax, st[x], st[key], st["branch"])
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        ax.legend(fontsize=6)
    return _save(fig, path)


def transients(series: Sequence[tuple[np.ndarray, np.ndarray]], path,
               fits: Sequence[TransientFit | None] | None = None,
               labels: Sequence[str] | None = None, figsize=(6.0, 4.5), dpi: int = 100) -> str:
    """Velocity transients V(t) [d̄/t0] vs time since the step [t0], with the
    fitted v_ss + B1·exp(−t/zeta_v) as dashed lines."""
    fig, axes = _figure(figsize=figsize, dpi=dpi)
    ax = axes[0, 0]
    for n, (t, v) in enumerate(series):
        t = np.asarray(t, dtype=float)
        fit = fits[n] if fits is not None else None
        t_ref = fit.t_start if fit is not None else float(t[0])
        lab = labels[n] if labels is not None else f"step {n}"
        line, = ax.plot(t - t_ref, v, lw=1.0, label=lab)
        if fit is not None:
            ax.plot(t - t_ref, fit.predict(t), "--", color=line.get_color(), lw=1.2,
                    label=f"fit zeta_v={fit.zeta_v:.3g} t0")
    ax.set_xlabel("t − t_step [t0]")
    ax.set_ylabel(V_LABEL)
    ax.legend(fontsize=7)
    return _save(fig, path)


def space_time(t: np.ndarray, z: np.ndarray, shear_rate: np.ndarray, path,
               pressure: np.ndarray | None = None, z_pressure: np.ndarray | None = None,
               figsize=(7.0, 6.0), dpi: int = 100) -> str:
    """Space–time sections: shear rate [1/t0] (and pore pressure [E]) as
    functions of time t [t0] (x axis) and height z [d̄] (y axis).

    ``shear_rate`` and ``pressure`` have shape (len(z), len(t)); pressure may
    use its own heights ``z_pressure`` (e.g. the fluid grid rows).
    """
    panels = [("shear rate [1/t0]", np.asarray(shear_rate, float), np.asarray(z, float),
               "viridis")]
    if pressure is not None:
        zp = np.asarray(z if z_pressure is None else z_pressure, float)
        panels.append(("excess pore pressure P [E]", np.asarray(pressure, float), zp,
                       "coolwarm"))
    fig, axes = _figure(len(panels), 1, figsize=figsize, dpi=dpi)
    for ax, (label, c, zz, cmap) in zip(axes[:, 0], panels, strict=True):
        mesh = ax.pcolormesh(np.asarray(t, float), zz, c, shading="auto", cmap=cmap)
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel(T_LABEL)
        ax.set_ylabel("z [d̄]")
    return _save(fig, path)


def dilation_before_failure(t: np.ndarray, dilation: np.ndarray, velocity: np.ndarray, path,
                            t_failure: float | None = None,
                            events: EventCatalogue | Sequence | None = None,
                            pressure: np.ndarray | None = None,
                            figsize=(7.0, 6.0), dpi: int = 100) -> str:
    """Dilation [d̄], velocity V [d̄/t0] (and pore pressure [E]) versus time [t0]
    before failure, with slip-event onsets and the failure onset marked."""
    n = 3 if pressure is not None else 2
    fig, axes = _figure(n, 1, figsize=figsize, dpi=dpi)
    axs = axes[:, 0]
    axs[0].plot(t, dilation, color="tab:purple")
    axs[0].set_ylabel("dilation [d̄]")
    axs[1].plot(t, velocity, color="tab:blue")
    axs[1].set_ylabel(V_LABEL)
    if pressure is not None:
        axs[2].plot(t, pressure, color="tab:orange")
        axs[2].set_ylabel("P [E]")
    evs = events.events if isinstance(events, EventCatalogue) else (events or [])
    for ax in axs:
        for e in evs:
            ax.axvline(field(e, "onset"), color="0.6", lw=0.6, ls=":")
        if t_failure is not None and np.isfinite(t_failure):
            ax.axvline(t_failure, color="tab:red", lw=1.0, ls="--")
        ax.set_xlabel(T_LABEL)
    return _save(fig, path)


def _periodic_segments(x: np.ndarray, z: np.ndarray, i: np.ndarray, j: np.ndarray,
                       box_length: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Segments from grain i to the nearest periodic image of j (and, for pairs
    that cross the boundary, also from j to the nearest image of i) so force
    chains are drawn across the periodic seam instead of across the box."""
    dx = x[j] - x[i]
    if box_length:
        dx = dx - box_length * np.round(dx / box_length)
    a = np.stack([np.column_stack([x[i], z[i]]),
                  np.column_stack([x[i] + dx, z[j]])], axis=1)
    idx = np.arange(i.size)
    if box_length:
        cross = np.abs(x[j] - x[i]) > box_length / 2
        b = np.stack([np.column_stack([x[j][cross], z[j][cross]]),
                      np.column_stack([x[j][cross] - dx[cross], z[i][cross]])], axis=1)
        return np.concatenate([a, b]), np.concatenate([idx, idx[cross]])
    return a, idx


def layer(x: np.ndarray, z: np.ndarray, radius: np.ndarray, vx: np.ndarray, path,
          i: np.ndarray | None = None, j: np.ndarray | None = None,
          force: np.ndarray | None = None, box_length: float | None = None,
          max_linewidth: float = 3.0, figsize=(8.0, 5.0), dpi: int = 100) -> str:
    """Picture of the layer: grains (centres x, z and radii [d̄]) as circles
    coloured by v_x [d̄/t0]; contact-force chains between pairs (i, j) as black
    segments of width proportional to the normal force [E·d̄²]."""
    x, z, radius, vx = (np.asarray(a, dtype=float) for a in (x, z, radius, vx))
    fig, axes = _figure(figsize=figsize, dpi=dpi)
    ax = axes[0, 0]
    circles = PatchCollection([Circle((a, b), r) for a, b, r in zip(x, z, radius)],
                              cmap="coolwarm", edgecolor="0.3", linewidth=0.2, alpha=0.85)
    circles.set_array(vx)
    ax.add_collection(circles)
    fig.colorbar(circles, ax=ax, label="v_x [d̄/t0]")
    if i is not None and j is not None and force is not None and len(force):
        i, j = np.asarray(i, dtype=int), np.asarray(j, dtype=int)
        f = np.abs(np.asarray(force, dtype=float))
        segs, which = _periodic_segments(x, z, i, j, box_length)
        fmax = float(f.max()) if f.max() > 0 else 1.0
        ax.add_collection(LineCollection(segs, linewidths=max_linewidth * f[which] / fmax,
                                         colors="k", zorder=3))
    pad = float(radius.max()) if radius.size else 1.0
    x_lo, x_hi = (0.0, box_length) if box_length else (x.min() - pad, x.max() + pad)
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(z.min() - pad, z.max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [d̄]")
    ax.set_ylabel("z [d̄]")
    return _save(fig, path)
