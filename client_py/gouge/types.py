"""Plain result objects of the client (nondimensional values; see Units).

Units: length d̄ (mean grain diameter), stress E (grain Young's modulus), time
t0, velocity d̄/t0. ``Units`` (from ``Client.info().units``) converts to SI.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np


@dataclass(frozen=True)
class Units:
    """SI size of the nondimensional units of the running scene."""

    length_m: float      # d̄ [m]
    mass_kg: float       # m̄ [kg]
    stress_pa: float     # E [Pa]
    time_s: float        # t0 [s]
    velocity_m_s: float  # d̄/t0 [m/s]
    force_n: float       # E·d̄² [N]
    energy_j: float      # E·d̄³ [J]

    @classmethod
    def from_proto(cls, u) -> "Units":
        return cls(u.length_m, u.mass_kg, u.stress_pa, u.time_s, u.velocity_m_s, u.force_n, u.energy_j)


@dataclass(frozen=True)
class Info:
    """Server and scene description (``Client.info()``)."""

    server_version: str
    protocol: int
    scene_name: str
    scene_json: str
    units: Units
    dt: float              # time step [t0]
    grains: int            # all grains, walls included
    interior_grains: int
    box_length: float      # periodic length l [d̄]
    wet: bool
    pub_endpoint: str
    run_file: str
    capabilities: List[str]
    loads: Dict[str, float]  # current tau, sigma_n, p_inj [E]
    step: int


@dataclass(frozen=True)
class RunStatus:
    state: str           # idle, running, paused
    run_id: int
    steps_done: int
    max_steps: int
    last_finished: int   # id of the last finished run (0: none)
    last_reason: str     # steps, duration, condition:<kind>, max_duration, stopped, superseded, restored
    last_end_step: int

    @classmethod
    def from_proto(cls, s) -> "RunStatus":
        state = {1: "idle", 2: "running", 3: "paused"}.get(s.state, "unknown")
        return cls(state, s.run_id, s.steps_done, s.max_steps, s.last_finished, s.last_reason,
                   s.last_end_step)


_OBSERVABLES = ("sigma_eff", "mu", "velocity", "velocity_z", "slip", "dilation", "thickness",
                "shear_rate", "porosity", "coordination", "coordination_no_rattlers",
                "rattler_fraction", "kinetic_energy", "wall_contact_fx", "wall_contact_fz",
                "mean_pressure", "top_pressure", "bottom_flux", "diffusivity", "diffusion_time")


@dataclass(frozen=True)
class State:
    """Observables at one step (SPEC §5), nondimensional.

    step [steps], time [t0]; tau, sigma_n, p_inj, sigma_eff [E]; mu [1];
    velocity, velocity_z [d̄/t0]; slip, dilation, thickness [d̄];
    shear_rate [1/t0]; porosity, coordination [1]; kinetic_energy [E·d̄³];
    wall_contact_fx/fz [E·d̄²].
    """

    step: int
    time: float
    tau: float
    sigma_n: float
    p_inj: float
    sigma_eff: float
    mu: float
    velocity: float
    velocity_z: float
    slip: float
    dilation: float
    thickness: float
    shear_rate: float
    porosity: float
    coordination: float
    coordination_no_rattlers: float
    rattler_fraction: float
    kinetic_energy: float
    wall_contact_fx: float
    wall_contact_fz: float
    mean_pressure: float = 0.0   # [E]; the five pore-fluid fields are 0 in a dry scene
    top_pressure: float = 0.0    # [E]
    bottom_flux: float = 0.0     # [d̄/t0]
    diffusivity: float = 0.0     # [d̄²/t0]
    diffusion_time: float = 0.0  # [t0]
    state_hash: int = 0          # World::state_hash; 0 while a run steps (idle or paused: exact)
    frames_dropped: int = 0
    status: Optional[RunStatus] = None
    profiles: Optional[Dict[str, np.ndarray]] = None

    @classmethod
    def from_observables(cls, o, **extra) -> "State":
        values = {name: getattr(o, name) for name in _OBSERVABLES}
        return cls(step=o.step, time=o.time, tau=o.loads.tau, sigma_n=o.loads.sigma_n,
                   p_inj=o.loads.p_inj, **values, **extra)

    def si(self, units: Units) -> Dict[str, float]:
        """The same values in SI: s, Pa, m/s, m, 1/s, J, N (dimensionless ones unchanged)."""
        u = units
        scale = dict(time=u.time_s, tau=u.stress_pa, sigma_n=u.stress_pa, p_inj=u.stress_pa,
                     sigma_eff=u.stress_pa, velocity=u.velocity_m_s, velocity_z=u.velocity_m_s,
                     slip=u.length_m, dilation=u.length_m, thickness=u.length_m,
                     shear_rate=1.0 / u.time_s, kinetic_energy=u.energy_j,
                     wall_contact_fx=u.force_n, wall_contact_fz=u.force_n)
        out = {"step": self.step}
        for name in ("time", "tau", "sigma_n", "p_inj") + _OBSERVABLES:
            out[name] = getattr(self, name) * scale.get(name, 1.0)
        return out


@dataclass(frozen=True)
class RunResult:
    """A finished run: its id, first and last step and why it ended."""

    run_id: int
    start_step: int
    end_step: int
    reason: str


@dataclass(frozen=True)
class Event:
    """A diagnostics event: load_changed, run_started, run_finished, failure,
    arrest, slip_event, restored, error. ``value``: slip [d̄] for slip_event,
    velocity [d̄/t0] for failure/arrest."""

    seq: int
    step: int
    time: float
    kind: str
    detail: str
    value: float
    run_id: int
    loads: Dict[str, float] = field(default_factory=dict)


def profiles_to_arrays(p) -> Dict[str, np.ndarray]:
    """z [d̄], velocity_x [d̄/t0], shear_rate [1/t0], porosity [1]; pressure [E]
    (excess pore pressure, wet scenes only)."""
    out = {name: np.asarray(getattr(p, name), dtype=float)
           for name in ("z", "velocity_x", "shear_rate", "porosity")}
    if len(p.pressure):
        out["pressure"] = np.asarray(p.pressure, dtype=float)
    return out


def loads_dict(l) -> Dict[str, float]:
    return {"tau": l.tau, "sigma_n": l.sigma_n, "p_inj": l.p_inj}
