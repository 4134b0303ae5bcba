"""The sweep verb's command line: mistakes get one line naming what is wrong,
before any cluster starts; the Slurm recipe is valid shell."""
import json
import subprocess
import sys

import pytest

from sweep_support import ROOT, environment, steady_spec, write_spec


def sweep_cli(cache, *args):
    return subprocess.run([sys.executable, "-m", "gouge", "sweep", *args], env=environment(cache),
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("args, message", [
    (["SPEC"], "give the sweep folder with --out DIR"),
    (["SPEC", "--out", "OUT", "--scheduler", "tcp://127.0.0.1:1", "--scheduler-file", "f.json"],
     "give --scheduler or --scheduler-file, not both"),
    (["SPEC", "--out", "OUT", "--tls-ca-file", "ca.pem"], "TLS needs --tls-ca-file, --tls-cert and --tls-key"),
    (["SPEC", "extra", "--out", "OUT"], "unexpected argument 'extra'"),
])
def test_command_line_mistakes_are_named(tmp_path, cache_dir, args, message):
    spec = write_spec(tmp_path, steady_spec())
    r = sweep_cli(cache_dir, *[str(spec) if a == "SPEC" else str(tmp_path / a) if a == "OUT" else a
                               for a in args])
    assert r.returncode != 0
    assert message in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_a_bad_spec_file_is_refused_with_its_key_and_nothing_is_written(tmp_path, cache_dir):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(dict(steady_spec(), seeds=-2)))
    r = sweep_cli(cache_dir, str(spec), "--out", str(tmp_path / "out"))
    assert r.returncode == 2
    assert "sweep spec key 'seeds' = -2" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()
    spec.write_text("{\"scene\": ")
    r = sweep_cli(cache_dir, str(spec), "--out", str(tmp_path / "out"))
    assert r.returncode == 2 and "valid JSON (line 1" in r.stderr


def test_status_of_a_folder_that_is_no_sweep(tmp_path, cache_dir):
    r = sweep_cli(cache_dir, "status", str(tmp_path))
    assert r.returncode == 2 and "not a sweep folder" in r.stderr and "Traceback" not in r.stderr


def test_the_slurm_recipe_is_valid_shell_and_starts_the_cluster_with_srun():
    script = ROOT / "deploy" / "slurm" / "gouge-sweep.sbatch"
    subprocess.run(["bash", "-n", str(script)], check=True)
    text = script.read_text()
    assert "distributed.cli.dask_scheduler" in text
    assert "srun" in text and "distributed.cli.dask_worker" in text and "--nthreads 1" in text
    assert "-m gouge sweep" in text and "--scheduler-file" in text


def test_tables_are_written_again_from_the_folder_alone(tmp_path, cache_dir):
    from gouge import sweep

    out = tmp_path / "out"
    sweep.run(steady_spec(seeds=2), out, sweep.Cluster(workers=1), progress=False, cache=str(cache_dir),
              printer=lambda line: None)
    before = (out / "summary.csv").read_text()
    for name in ("cases.csv", "summary.csv"):
        (out / name).unlink()
    r = sweep_cli(cache_dir, "tables", str(out))
    assert r.returncode == 0 and "(2 cases)" in r.stdout
    assert (out / "summary.csv").read_text() == before
    assert sweep_cli(cache_dir, "tables", str(tmp_path)).returncode == 2


def _fake_sweep(folder, values):
    """A sweep folder of finished cases whose results hold the scalar x = values."""
    cases = []
    for k, x in enumerate(values):
        case = folder / "cases" / f"case{k}"
        case.mkdir(parents=True)
        (case / "case.json").write_text(json.dumps({"id": f"case{k}", "axes": {}, "seed": k + 1}))
        (case / "status.json").write_text(json.dumps({"state": "done", "attempt": 1}))
        (case / "results.json").write_text(json.dumps({"scalars": {"x_t0": x, "only_here": 1.0}}))
        cases.append(f"case{k}")
    (folder / "sweep.json").write_text(json.dumps({"cases": cases}))
    return folder


def test_compare_gives_the_difference_of_means_with_its_standard_error(tmp_path, cache_dir):
    import math

    import numpy as np

    from gouge.sweep.compare import compare

    a, b = [1.0, 2.0, 4.0], [5.0, 6.0, 9.0, 10.0]
    row, = compare(_fake_sweep(tmp_path / "a", a), _fake_sweep(tmp_path / "b", b), ["x_t0"])
    se = math.hypot(np.std(a, ddof=1) / math.sqrt(3), np.std(b, ddof=1) / math.sqrt(4))
    assert row["difference"] == pytest.approx(np.mean(b) - np.mean(a), rel=1e-12)
    assert row["stderr_difference"] == pytest.approx(se, rel=1e-12)
    assert row["n_a"] == 3 and row["n_b"] == 4
    r = sweep_cli(cache_dir, "compare", str(tmp_path / "a"), str(tmp_path / "b"), "--quantity", "x_t0")
    assert r.returncode == 0 and "x_t0" in r.stdout
    r = sweep_cli(cache_dir, "compare", str(tmp_path / "a"), str(tmp_path / "b"), "--quantity", "y")
    assert r.returncode == 2 and "not a scalar of both sweeps: y" in r.stderr
    r = sweep_cli(cache_dir, "compare", str(tmp_path / "a"))
    assert r.returncode != 0 and "give 2 sweep folder(s)" in r.stderr
