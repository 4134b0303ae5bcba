"""Pore pressure reaches the client and the run file of a wet scene."""
import json
import math

import h5py
import numpy as np
import pytest

from gouge import Server


def test_pressure_in_query_profiles_grid_and_run_file(wet_scene_file, cache_dir, tmp_path):
    run_file = tmp_path / "wet.h5"
    with Server(scene=wet_scene_file, cache=cache_dir, run_file=run_file) as s, s.client() as c:
        c.set_stream(record_every=50, profile_every=100, profile_bins=8)
        p_inj = 0.4e-3
        c.set_load(p_inj=p_inj)
        c.run(duration=300.0)
        state = c.query(profile_bins=8)
        # The reservoir pressure has had time to diffuse through the thin layer:
        # mean and top pressure are positive and not above the reservoir's (no
        # source can push P above P_inj in a layer that is barely deforming, beyond
        # a small dilatancy/compaction excursion, hence the 20 % margin).
        assert 0.0 < state.mean_pressure <= 1.2 * p_inj
        assert 0.0 < state.top_pressure <= 1.2 * p_inj
        assert state.diffusivity > 0 and state.diffusion_time > 0
        profile = state.profiles["pressure"]
        assert profile.shape == (8,) and np.all(np.isfinite(profile))
        grid = c.pressure_grid()
        assert grid is not None and grid["pressure"].ndim == 2
        # Row 0 of the grid is the bottom wall face, held at P_inj.
        assert np.allclose(grid["pressure"][0], p_inj, rtol=1e-12)
        assert grid["dx"] > 0 and grid["dz"] > 0
        # z0: the bottom wall face, half a mean diameter above the bottom wall grains' mean z.
        snap = c.snapshot()
        bottom = snap["z"][snap["kind"] == 1]
        assert grid["z0"] == pytest.approx(bottom.mean() + 0.5, rel=1e-12)
        # The model's own fields on the same nodes: the server's diffusivity
        # is k_eff/(eta·beta·phi_mean), k_eff the series mean over rows of
        # each row's mean k, phi_mean the area-weighted mean porosity (the
        # wall-face row of a cell grid has no area). Rebuilt from the grid's
        # fields it must agree to rounding: a mismatch means the fields are
        # not the ones the solver uses.
        phi, k = grid["porosity"], grid["permeability"]
        assert phi.shape == k.shape == grid["pressure"].shape
        assert np.all((phi > 0) & (phi < 1)) and np.all(k > 0)
        nz, dz = phi.shape[0], grid["dz"]
        if grid["row_z"][1] < dz:  # cells: row 0 the wall face, no area
            heights = np.r_[0.0, np.full(nz - 1, dz)]
        else:  # wall rows: the two wall rows own half a row each
            heights = np.r_[0.5 * dz, np.full(nz - 2, dz), 0.5 * dz]
        k_eff = heights.sum() / np.sum(heights / k.mean(axis=1))
        phi_mean = np.sum(heights * phi.mean(axis=1)) / heights.sum()
        fluid = json.loads(c.info().scene_json)["fluid"]
        assert k_eff / (fluid["eta"] * fluid["beta"] * phi_mean) == pytest.approx(state.diffusivity, rel=1e-9)
    with h5py.File(run_file, "r") as f:
        group = next(iter(f["profiles"].values()))
        assert group["pressure"].shape[1] == 8 and group["pressure"].shape[0] >= 2
        assert "mean_pressure" in f["series"]


def test_dry_scene_has_no_pressure(client):
    assert client.pressure_grid() is None
    state = client.query(profile_bins=4)
    assert state.mean_pressure == 0.0 and "pressure" not in state.profiles


def test_wet_checkpoint_restores_bit_for_bit(wet_scene_file, cache_dir, tmp_path):
    """Restoring a wet checkpoint and running N steps gives the state hash of
    running on without interruption (pressure field and grid included)."""
    with Server(scene=wet_scene_file, cache=cache_dir, data_dir=tmp_path) as s, s.client() as c:
        c.set_load(p_inj=0.3e-3)
        c.run(steps=300)
        c.checkpoint("wet.state")
        c.run(steps=400)
        straight = c.query().state_hash
        c.restore("wet.state")
        c.run(steps=400)
        assert c.query().state_hash == straight


def test_snapshot_carries_contact_forces(client):
    """The snapshot's pairs are touching pairs, and their forces carry the
    applied normal load: the z force of all pairs on the top wall, averaged
    over a few snapshots of a layer at rest, is sigma_n·l within 2 % (the
    layer still rings slightly; the exact balance is tested in C++)."""
    client.run(duration=2000.0)  # let the creep after the initial tau die out
    ratios = []
    for _ in range(5):
        client.run(duration=50.0)
        s = client.snapshot()
        i, j = s["contact_i"], s["contact_j"]
        fn, ft = s["contact_normal_force"], s["contact_tangential_force"]
        assert len(i) > 0 and np.all(fn >= 0)
        dx = s["x"][i] - s["x"][j]
        dx -= s["box_length"] * np.round(dx / s["box_length"])
        dz = s["z"][i] - s["z"][j]
        r = np.hypot(dx, dz)
        assert np.all(r < s["radius"][i] + s["radius"][j])
        nx, nz = dx / r, dz / r  # unit normal from j to i; tangent (-nz, nx)
        force_z_on_i = fn * nz + ft * nx
        on_top = s["kind"][j] == 2  # wall grains are always the second of a pair
        ratios.append(-np.sum(force_z_on_i[on_top]) / (client.query().sigma_n * s["box_length"]))
    assert abs(np.mean(ratios) - 1.0) < 0.02, ratios


def test_info_says_which_fluid_model_applies(wet_scene_file, cache_dir):
    # At the test layer's permeability the pressure lags the grains measurably
    # (t_diff/zeta_v above 1e-3): coupled fits, drained is flagged as poor; at
    # a permeability 1e4 times higher the drained limit applies.
    import json
    from gouge import Server
    base = json.loads(open(wet_scene_file).read())
    base.setdefault("fluid", {})
    notes = {}
    for name, fluid in (("coupled", {}), ("drained", {"model": "drained"}),
                        ("fast-drained", {"model": "drained", "k_c": 1e-2})):
        scene = dict(base, fluid=dict(base["fluid"], **fluid))
        with Server(scene=scene, cache=cache_dir) as s, s.client() as c:
            notes[name] = c.info()
    assert notes["coupled"].fluid_model == "coupled" and not notes["coupled"].fluid_model_poor
    assert notes["drained"].fluid_model == "drained"
    ratio = notes["drained"].diffusion_over_momentum
    assert notes["drained"].fluid_model_poor == (ratio > 1e-3), notes["drained"].fluid_model_note
    assert "t_diff" in notes["drained"].fluid_model_note and "zeta_v" in notes["drained"].fluid_model_note
    fast = notes["fast-drained"]
    assert fast.diffusion_over_momentum < 1e-3 and not fast.fluid_model_poor
    assert "drained limit applies" in fast.fluid_model_note


def test_undrained_model_through_the_service(wet_scene_file, cache_dir):
    # Info flags "undrained" where diffusion is fast (the test layer's ratio
    # is far below 100) and not where k_c is 1e6 times lower; a P_inj step
    # then reaches the layer's one pressure on its t_diff, between 0 and P_inj.
    import json
    from gouge import Server
    base = json.loads(open(wet_scene_file).read())
    for fluid, poor in (({"model": "undrained"}, True), ({"model": "undrained", "k_c": 3e-12}, False)):
        with Server(scene=dict(base, fluid=fluid), cache=cache_dir) as s, s.client() as c:
            info = c.info()
            assert info.fluid_model == "undrained" and info.fluid_model_poor == poor, info.fluid_model_note
            assert (info.diffusion_over_momentum < 100) == poor  # model_choice.h's limit
    with Server(scene=dict(base, fluid={"model": "undrained", "k_c": 1e-6}), cache=cache_dir) as s, \
            s.client() as c:
        sigma_n = c.query().sigma_n
        c.set_load(p_inj=0.2 * sigma_n)
        t_diff = c.query().diffusion_time
        c.run(duration=t_diff)
        q = c.query()
    assert q.top_pressure == q.mean_pressure
    # After one t_diff the slowest mode has come 1 − 1/e of the way, less
    # what the layer's swelling took: as sigma' falls the skeleton swells,
    # which lowers P (consolidation; measured here, 0.67 of the mode).
    assert 0.3 < q.top_pressure / (0.2 * sigma_n * (1 - math.exp(-1))) < 1.0, q.top_pressure

