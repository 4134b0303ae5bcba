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
    # Wet scenes: the fluid model in force, t_diff/zeta_v of the layer now,
    # and a line saying which model applies (docs/fluid.md); "" / 0 when dry.
    fluid_model: str = ""
    diffusion_over_momentum: float = 0.0
    fluid_model_note: str = ""
    fluid_model_poor: bool = False
    # The preset the time knobs in force are (fast | balanced | reference,
    # named by the scene or not; "" none) and what the accuracy frontier
    # measured for it ("" where not measured on this fluid form;
    # docs/accuracy.md, "Presets").
    accuracy_preset: str = ""
    accuracy_measured: str = ""
    # The time knobs in force: c_dt, n_f and the coupling (wet; 0 / "" dry),
    # and one line saying so with the preset they are.
    c_dt: float = 0.0
    n_f: int = 0
    fluid_coupling: str = ""
    time_knobs: str = ""
    # Threads of the step and why that many (--threads, the scene, the layer's
    # size, or the CPUs the process may use: affinity mask, cgroup quota).
    threads: int = 0
    threads_source: str = ""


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
                "mean_pressure", "top_pressure", "bottom_flux", "diffusivity", "diffusion_time",
                "clamped_porosity_nodes")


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
    clamped_porosity_nodes: float = 0.0  # fluid-grid nodes at a porosity clamp bound [1]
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
        """The same values in SI (units in STATE_UNITS): s, Pa, m/s, m, 1/s,
        m²/s, J, N; dimensionless ones unchanged."""
        out = {"step": self.step}
        for name in ("time", "tau", "sigma_n", "p_inj") + _OBSERVABLES:
            out[name] = getattr(self, name) * si_factor(name, units)
        return out

    def with_units(self, units: Units) -> Dict[str, object]:
        """Every value twice, nondimensional and SI, each with its unit:
        {"tau": {"E": 2e-4, "Pa": 2e6}, ...} (``query --si`` prints this)."""
        out: Dict[str, object] = {"step": self.step}
        for name in ("time", "tau", "sigma_n", "p_inj") + _OBSERVABLES:
            nd, si = STATE_UNITS[name]
            value = getattr(self, name)
            out[name] = {nd: value} if nd == si else {nd: value, si: value * si_factor(name, units)}
        return out


#: name -> (nondimensional unit, SI unit) of every State value.
STATE_UNITS = {
    "time": ("t0", "s"), "tau": ("E", "Pa"), "sigma_n": ("E", "Pa"), "p_inj": ("E", "Pa"),
    "sigma_eff": ("E", "Pa"), "mu": ("1", "1"), "velocity": ("d̄/t0", "m/s"),
    "velocity_z": ("d̄/t0", "m/s"), "slip": ("d̄", "m"), "dilation": ("d̄", "m"),
    "thickness": ("d̄", "m"), "shear_rate": ("1/t0", "1/s"), "porosity": ("1", "1"),
    "coordination": ("1", "1"), "coordination_no_rattlers": ("1", "1"),
    "rattler_fraction": ("1", "1"), "kinetic_energy": ("E·d̄³", "J"),
    "wall_contact_fx": ("E·d̄²", "N"), "wall_contact_fz": ("E·d̄²", "N"),
    "mean_pressure": ("E", "Pa"), "top_pressure": ("E", "Pa"), "bottom_flux": ("d̄/t0", "m/s"),
    "diffusivity": ("d̄²/t0", "m²/s"), "diffusion_time": ("t0", "s"),
    "clamped_porosity_nodes": ("1", "1"),
}


def si_factor(name: str, units: Units) -> float:
    """SI size of the nondimensional unit of State value `name`."""
    u = units
    return {"t0": u.time_s, "E": u.stress_pa, "d̄/t0": u.velocity_m_s, "d̄": u.length_m,
            "1/t0": 1.0 / u.time_s, "E·d̄³": u.energy_j, "E·d̄²": u.force_n,
            "d̄²/t0": u.length_m ** 2 / u.time_s, "1": 1.0}[STATE_UNITS[name][0]]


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
