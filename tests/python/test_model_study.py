"""The model study's arithmetic on a hand-made sweep folder whose answers are
known: differences from the coupled model are taken per packing (paired),
so a constant offset between two models comes out exact with no error even
where the packings scatter widely."""
import csv
import json
import math

import pytest

from gouge.studies import models as model_study


def _case(folder, k_c, model, seed, velocity, dilation, porosity, ratio):
    case = folder / "cases" / f"{model}-{k_c:g}-{seed}"
    case.mkdir(parents=True)
    scalars = {"velocity_d_per_t0_at_0.45": velocity, "dilation_d_at_0.45": dilation,
               "porosity_at_0.45": porosity, "mu_at_0.45": 0.45, "diffusion_over_momentum": ratio}
    (case / "results.json").write_text(json.dumps({"case_id": case.name, "seed": seed, "scalars": scalars,
                                                   "axes": {"fluid.k_c": k_c, "fluid.model": model}}))


@pytest.fixture
def sweep(tmp_path):
    # Packings scatter by a factor of 4 in V; undrained is 0.5 times coupled
    # plus nothing else, drained is coupled + 0.01 d̄/t0 exactly.
    for seed, v in zip((1, 2, 3, 4), (0.01, 0.02, 0.03, 0.04)):
        for k_c, ratio in ((1e-7, 0.09), (1e-10, 90.0)):
            _case(tmp_path, k_c, "coupled", seed, v, 0.2 * seed, 0.20, ratio)
            _case(tmp_path, k_c, "undrained", seed, 0.5 * v, 0.2 * seed - 0.05, 0.19, ratio)
            _case(tmp_path, k_c, "drained", seed, v + 0.01, 0.2 * seed, 0.20, ratio)
    return tmp_path


def test_differences_are_paired_by_packing(sweep, tmp_path):
    summary = model_study.summarise(model_study.case_rows(sweep))
    by = {(e["k_c_d2"], e["model"]): e for e in summary}
    drained = by[(1e-7, "drained")]["velocity_d_per_t0_minus_coupled"]
    assert drained["n"] == 4 and drained["mean"] == pytest.approx(0.01, abs=1e-15)
    assert drained["se"] == pytest.approx(0.0, abs=1e-15)  # unpaired, it would be ~0.008
    undrained = by[(1e-10, "undrained")]
    # −0.5·v over v = 0.01..0.04: mean −0.0125, se = 0.5·std(v)/2
    assert undrained["velocity_d_per_t0_minus_coupled"]["mean"] == pytest.approx(-0.0125)
    assert undrained["velocity_d_per_t0_minus_coupled"]["se"] == pytest.approx(0.5 * 0.0129099 / 2, rel=1e-4)
    assert undrained["dilation_d_minus_coupled"]["mean"] == pytest.approx(-0.05)
    assert undrained["ratio"]["mean"] == pytest.approx(90.0)
    coupled = by[(1e-10, "coupled")]
    assert coupled["velocity_d_per_t0"]["mean"] == pytest.approx(0.025)
    assert math.isnan(coupled["velocity_d_per_t0_minus_coupled"]["mean"])


def test_run_writes_the_table_csvs_and_figure(sweep, tmp_path):
    out = tmp_path / "out"
    table = model_study.run(sweep, out)
    assert table.splitlines()[0].startswith("| k_c")
    assert len(table.splitlines()) == 2 + 6  # two k_c × three models
    rows = list(csv.DictReader((out / "model_summary.csv").open()))
    assert {r["model"] for r in rows} == {"coupled", "undrained", "drained"}
    assert (out / "models_vs_ratio.png").stat().st_size > 10_000


def test_a_sweep_without_the_two_axes_is_refused(tmp_path):
    case = tmp_path / "cases" / "a"
    case.mkdir(parents=True)
    (case / "results.json").write_text(json.dumps({"axes": {"fluid.k_c": 1e-7}, "scalars": {}}))
    with pytest.raises(ValueError, match="fluid.model"):
        model_study.case_rows(tmp_path)
