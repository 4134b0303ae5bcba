"""steady_shear says when a hold was too short: V still rising over the
averaging window is flagged (scalar, log and warning), a steady one is not."""
import types

import pytest

from gouge.protocols import registry
from gouge.protocols.steady_shear import steady_shear


class LayerOnAClock:
    """A stand-in for a client: V [d̄/t0] a function of the time since the
    last tau step; slip its integral (exact for the piecewise-linear V used)."""

    def __init__(self, velocity):
        self.velocity_of, self.time, self.slip, self.since, self.loads = velocity, 0.0, 0.0, 0.0, []

    def info(self):
        return types.SimpleNamespace(wet=False)

    def set_load(self, **loads):
        self.loads.append(loads)
        self.since = self.time

    def run(self, duration, timeout=None):
        v0, v1 = (self.velocity_of(self.time - self.since), self.velocity_of(self.time + duration - self.since))
        self.slip += 0.5 * (v0 + v1) * duration
        self.time += duration

    def query(self):
        return types.SimpleNamespace(sigma_n=1e-3, p_inj=0.0, time=self.time, slip=self.slip,
                                     velocity=self.velocity_of(self.time - self.since),
                                     porosity=0.2, coordination=3.0, mu=0.4, dilation=0.0)


SETTINGS = {"tau_over_sigma_n": [0.4], "hold": 2000.0, "window": 1000.0, "sample_every": 50.0}


def test_a_velocity_still_rising_is_flagged():
    logs = []
    # 0.078 → 0.140 d̄/t0 over the hold, as a too-short hold once showed.
    out = steady_shear(LayerOnAClock(lambda t: 0.078 + 0.062 * t / 2000.0), SETTINGS, logs.append)
    assert out["scalars"]["steady_at_0.4"] == 0.0
    assert out["scalars"]["velocity_drift_at_0.4"] == pytest.approx(0.0155 / 0.1245, rel=1e-6)
    assert len(out["warnings"]) == 1 and "not steady" in out["warnings"][0]
    assert "hold it longer than 2000 t0" in out["warnings"][0]
    assert any(line.startswith("warning: ") for line in logs)


def test_a_steady_velocity_and_a_layer_at_rest_pass():
    for velocity in (lambda t: 0.1, lambda t: 1e-10 * (1 + t)):
        out = steady_shear(LayerOnAClock(velocity), SETTINGS, lambda line: None)
        assert out["scalars"]["steady_at_0.4"] == 1.0 and out["warnings"] == []


def test_the_check_refuses_a_tolerance_of_zero():
    def error(key, value, allowed):
        return ValueError(f"{key} = {value}: allowed {allowed}")

    with pytest.raises(ValueError, match=r"protocol.settings.steadiness_tolerance = 0.0: allowed > 0"):
        registry.check_settings("steady_shear", {**SETTINGS, "steadiness_tolerance": 0.0}, error)
