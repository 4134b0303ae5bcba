"""The shut-in study's arithmetic on hand-made family sweep folders whose
answers are known: arrest probabilities with binomial errors, outcome means
over the triggered packings only, grouping by k_c and variant."""
import csv
import json
import math

import pytest

from gouge.studies import shut_in as shut_in_study


def _case(folder, name, k_c, seed, outcomes):
    case = folder / "cases" / name
    case.mkdir(parents=True)
    (case / "scene.json").write_text(json.dumps({"fluid": {"k_c": k_c}}))
    variants = []
    for variant, (triggered, arrested, slip) in outcomes:
        label = ",".join([variant["controller"], *(f"{k}={v:g}" for k, v in variant.items() if k != "controller")])
        variants.append({"label": label, "variant": variant,
                         "result": {"triggered": triggered, "arrested": arrested, "failed": not arrested,
                                    "slip_after_trigger": slip, "time_to_arrest": 100.0 if arrested else None,
                                    "peak_velocity_after_trigger": 1e-3, "top_pressure_min_after_trigger": 2e-4,
                                    "trigger_p_inj": 4e-4}})
    (case / "results.json").write_text(json.dumps({"case_id": name, "seed": seed, "variants": variants}))


NONE = {"controller": "none"}
TL = {"controller": "traffic_light", "red_velocity": 1e-4}


def test_arrest_probability_and_slip_per_variant(tmp_path):
    sweep = tmp_path / "family"
    sweep.mkdir()
    (sweep / "sweep.json").write_text("{}")
    _case(sweep, "a", 1e-6, 1, [(NONE, (True, False, 8.0)), (TL, (True, True, 0.5))])
    _case(sweep, "b", 1e-6, 2, [(NONE, (True, False, 6.0)), (TL, (True, True, 0.7))])
    _case(sweep, "c", 1e-6, 3, [(NONE, (True, False, 7.0)), (TL, (True, False, 3.0))])
    _case(sweep, "d", 1e-6, 4, [(NONE, (False, False, None)), (TL, (False, False, None))])
    table = shut_in_study.run([sweep], tmp_path / "out")
    rows = {(r["label"], r["quantity"]): r for r in csv.DictReader(open(tmp_path / "out" / "shut_in_summary.csv"))}
    # 2 of the 3 triggered packings arrest under the traffic light: p = 2/3, se = sqrt(p(1-p)/3)
    arrest = rows[("traffic_light,red_velocity=0.0001", "arrested")]
    assert int(arrest["n"]) == 3 and float(arrest["mean"]) == pytest.approx(2 / 3)
    assert float(arrest["se"]) == pytest.approx(math.sqrt(2 / 9 / 3))
    slip = rows[("none", "slip_after_trigger_d")]
    assert float(slip["mean"]) == pytest.approx(7.0) and float(slip["se"]) == pytest.approx(1 / math.sqrt(3))
    assert "| 1e-06 | none | 3 / 4 | 0 ± 0 | 1 ± 0 |" in table
    assert (tmp_path / "out" / "slip_vs_threshold.png").stat().st_size > 10000


def test_a_sweep_of_another_protocol_is_refused_by_name(tmp_path):
    sweep = tmp_path / "loops"
    (sweep / "cases" / "x").mkdir(parents=True)
    (sweep / "sweep.json").write_text("{}")
    (sweep / "cases" / "x" / "results.json").write_text(json.dumps({"failure": {}}))
    with pytest.raises(ValueError, match="not a controller family"):
        shut_in_study.run([sweep], tmp_path / "out")
