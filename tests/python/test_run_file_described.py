"""A run file others can open without our docs: every dataset says its unit
and SI factor, and the XDMF file beside it describes the snapshots (grains,
contacts, pressure grid) with references to datasets that exist."""
import math
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from gouge import Server


@pytest.fixture(scope="module")
def wet_run(wet_scene_file, cache_dir, tmp_path_factory):
    path = tmp_path_factory.mktemp("described") / "run.h5"
    with Server(scene=wet_scene_file, cache=cache_dir, run_file=path) as s, s.client() as c:
        c.set_stream(record_every=50, profile_every=200, profile_bins=5)
        c.set_load(tau=0.3e-3, p_inj=0.2e-3)
        c.run(steps=400)
        c.snapshot(record=True)
        c.run(steps=200)
        c.snapshot(record=True)
        units = c.info().units
    return path, units


def test_every_dataset_carries_its_unit(wet_run):
    path, u = wet_run
    labelled = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                labelled[name] = (obj.attrs.get("units"), obj.attrs.get("si_units"),
                                  obj.attrs.get("si_factor"))
        f.visititems(visit)
    unlabelled = [n for n, (units, si, factor) in labelled.items() if units is None or si is None
                  or factor is None]
    assert not unlabelled
    assert len(labelled) > 60
    assert labelled["series/tau"] == ("E", "Pa", u.stress_pa)
    assert labelled["series/time"][:2] == ("t0", "s")
    assert labelled["series/time"][2] == pytest.approx(u.time_s)
    assert labelled["series/diffusivity"][2] == pytest.approx(u.length_m ** 2 / u.time_s)
    assert labelled["profiles/bins_5/pressure"][:2] == ("E", "Pa")
    assert labelled["journal/request"][0] == "text" and labelled["events/kind"][0] == "text"
    assert math.isnan(labelled["events/value"][2])  # its unit depends on the event kind
    snap = next(n for n in labelled if n.startswith("snapshots/") and n.endswith("/contact_normal_force"))
    assert labelled[snap] == ("E·d̄²", "N", pytest.approx(u.force_n))
    # Names the unit table does not know would be labelled "1": none may slip through.
    dimensionless = {n.rsplit("/", 1)[1] for n, (units, _, _) in labelled.items() if units == "1"}
    assert dimensionless <= {"mu", "porosity", "coordination", "coordination_no_rattlers",
                             "rattler_fraction", "clamped_porosity_nodes", "id", "kind", "request_id", "contacts",
                             "series_rows", "state_hash"}


def _hdf_items(root):
    return [d for d in root.iter("DataItem") if d.get("Format") == "HDF"]


def test_xdmf_parses_and_points_at_datasets_that_exist(wet_run):
    path, _ = wet_run
    xdmf = path.with_suffix(".xdmf")
    root = ET.parse(xdmf).getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    steps = root.find("Domain/Grid")
    assert steps.get("CollectionType") == "Temporal"
    with h5py.File(path, "r") as f:
        snapshots = sorted(f["snapshots"], key=lambda n: f["snapshots"][n].attrs["step"])
        assert [g.get("Name") for g in steps.findall("Grid")] == snapshots
        for item in _hdf_items(root):
            file_name, dataset = item.text.strip().split(":", 1)
            assert (xdmf.parent / file_name) == path
            assert dataset in f, f"{dataset} named in the XDMF is not in the run file"
            dims = tuple(int(d) for d in item.get("Dimensions").split())
            assert f[dataset].shape == dims, dataset
        for grid in steps.findall("Grid"):
            group = f["snapshots"][grid.get("Name")]
            assert float(grid.find("Time").get("Value")) == group.attrs["time"]
            grains, contacts, pressure = (grid.find(f"Grid[@Name='{n}']")
                                          for n in ("grains", "contacts", "pressure"))
            n = int(grains.find("Topology").get("NumberOfElements"))
            assert n == len(group["x"]) and grains.find("Geometry").get("GeometryType") == "XY"
            pairs = group["contacts"][:]
            assert len(pairs) == int(contacts.find("Topology").get("NumberOfElements")) > 0
            assert pairs.min() >= 0 and pairs.max() < n  # lines between grains of this snapshot
            assert np.all(group["contact_normal_force"][:] >= 0)
            nz, nx = (int(d) for d in pressure.find("Topology").get("Dimensions").split())
            assert group["pressure"].shape == (nz, nx)
            origin, spacing = pressure.findall("Geometry/DataItem")
            assert float(spacing.text.split()[0]) == pytest.approx(group.attrs["pressure_dz"])
            assert float(origin.text.split()[0]) == pytest.approx(group.attrs["pressure_z0"])
            assert all("[" in a.get("Name") for a in grid.iter("Attribute")
                       if not a.get("Name").startswith(("kind", "id"))), "attribute without a unit"


# Group attributes with a physical value, and those without one.
_PLAIN_ATTRIBUTES = {"format", "format_version", "gouge_version", "protocol_version", "hdf5_version",
                     "scene_name", "scene_json", "wet", "previous_run_file"}


def test_every_physical_group_attribute_carries_its_unit(wet_run):
    path, u = wet_run
    with h5py.File(path, "r") as f:
        groups = [f] + [f["snapshots"][n] for n in f["snapshots"]]
        assert len(groups) == 3
        for group in groups:
            attrs = dict(group.attrs)
            labels = {n for n in attrs if n.endswith(("_units", "_si_units", "_si_factor"))}
            physical = set(attrs) - labels - _PLAIN_ATTRIBUTES
            assert physical, group.name
            for name in physical:
                assert f"{name}_units" in attrs and f"{name}_si_units" in attrs \
                    and f"{name}_si_factor" in attrs, f"{group.name}: {name} has no unit"
        root = f.attrs
        assert (root["dt_units"], root["dt_si_units"]) == ("t0", "s")
        assert root["dt_si_factor"] == u.time_s
        assert (root["unit_stress_pa_units"], root["unit_stress_pa_si_factor"]) == ("Pa", 1.0)
        assert root["rho_s_kg_m3_units"] == "kg/m³"
        snap = next(iter(f["snapshots"].values()))
        assert (snap.attrs["step_units"], snap.attrs["time_units"]) == ("steps", "t0")
        assert snap.attrs["time_si_factor"] == u.time_s
        assert (snap.attrs["pressure_dx_units"], snap.attrs["pressure_dx_si_units"]) == ("d̄", "m")
        assert snap.attrs["pressure_z0_si_factor"] == u.length_m
