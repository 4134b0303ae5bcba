"""Sweeps on real Dask clusters with real servers: the tables hold what the
cases hold; a lost worker's case is retried and resumed; a killed driver's
sweep resumes, running only what was unfinished, to the same state hashes; a
refused scene or a limit fails its case only."""
import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from gouge import sweep
from sweep_support import (TINY_SCENE, alive, environment, results, run_sweep, running_with_checkpoint,
                           start_sweep, statuses, steady_spec, wait_for, write_spec)

#: Cases of a few seconds each, long enough to be interrupted after a checkpoint.
LONG = dict(hold=3000.0, taus=(0.4, 0.45))


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cache_dir):
    """The three seeds of the LONG spec run without interruption: their
    results by case id."""
    out = tmp_path_factory.mktemp("reference")
    report = sweep.run(steady_spec(**LONG, seeds=[1, 2, 3]), out, sweep.Cluster(workers=2),
                       progress=False, figures=False, cache=str(cache_dir), printer=lambda line: None)
    assert report.ok, report.failed
    return {case_id: results(out, case_id) for case_id in report.ran}


def test_eight_cases_on_an_embedded_cluster_fill_the_tables(tmp_path, cache_dir):
    spec = steady_spec(axes={"grid": {"contact.mu_g": [0.4, 0.5], "integration.c_dt": [0.15, 0.2]}},
                       seeds=2)
    lines = []
    report = sweep.run(spec, tmp_path, sweep.Cluster(workers=2), progress=False, cache=str(cache_dir),
                       printer=lines.append)
    assert report.ok and len(report.ran) == 8 and not report.skipped
    assert "8 cases" in lines[0] and "8 to run" in lines[0]
    with open(tmp_path / "cases.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 8
    quantity = "velocity_d_per_t0_at_0.4"
    by_group = {}
    for row in rows:
        r = results(tmp_path, row["case_id"])
        assert row["state"] == "done" and row["state_hash"] == r["state_hash"]
        assert float(row[quantity]) == r["scalars"][quantity]  # repr() round-trips exactly
        assert float(row["contact.mu_g"]) == r["axes"]["contact.mu_g"] and int(row["seed"]) == r["seed"]
        key = (r["axes"]["contact.mu_g"], r["axes"]["integration.c_dt"])
        by_group.setdefault(key, []).append(r["scalars"][quantity])
    with open(tmp_path / "summary.csv") as f:
        summary = [s for s in csv.DictReader(f) if s["quantity"] == quantity]
    assert len(summary) == 4
    for s in summary:
        values = np.array(by_group[(float(s["contact.mu_g"]), float(s["integration.c_dt"]))])
        assert int(s["n"]) == 2
        assert float(s["mean"]) == pytest.approx(values.mean(), rel=1e-12)
        assert float(s["stderr"]) == pytest.approx(values.std(ddof=1) / math.sqrt(2), rel=1e-12)
    assert (tmp_path / "figures" / f"{quantity}_vs_contact.mu_g.png").stat().st_size > 1000
    # Running it again runs nothing.
    again = sweep.run(spec, tmp_path, sweep.Cluster(workers=2), progress=False, figures=False,
                      cache=str(cache_dir), printer=lines.append)
    assert again.ran == [] and len(again.skipped) == 8


def test_a_killed_worker_is_replaced_and_its_case_resumed(tmp_path, cache_dir, reference):
    spec = write_spec(tmp_path, steady_spec(**LONG, seeds=[1]))
    out = tmp_path / "out"
    driver = start_sweep(spec, out, cache_dir, "--workers", "1")
    try:
        case_id, status = wait_for(lambda: running_with_checkpoint(out), what="a checkpoint")
        os.kill(status["pid"], signal.SIGKILL)  # the worker process running the case
        wait_for(lambda: not alive(status["server_pid"]), timeout=10, what="the server to die with its worker")
        output, _ = driver.communicate(timeout=300)
    finally:
        if driver.poll() is None:
            os.killpg(driver.pid, signal.SIGKILL)
    assert driver.returncode == 0, output
    r = results(out, case_id)
    assert r["attempts"] == 2 and r["resumed_from_step"] >= status["checkpoint"]["step"]
    assert r["state_hash"] == reference[case_id]["state_hash"]
    assert r["scalars"] == reference[case_id]["scalars"]


def test_a_killed_driver_resumes_only_what_was_unfinished(tmp_path, cache_dir, reference):
    spec = write_spec(tmp_path, steady_spec(**LONG, seeds=[1, 2, 3]))
    out = tmp_path / "out"
    driver = start_sweep(spec, out, cache_dir, "--workers", "1")

    def one_done_one_interruptible():
        states = [s.get("state") for s in statuses(out).values()]
        return "done" in states and running_with_checkpoint(out)

    try:
        case_id, status = wait_for(one_done_one_interruptible, timeout=180, what="a finished case and a checkpoint")
        os.kill(driver.pid, signal.SIGKILL)
        driver.wait(timeout=10)
        wait_for(lambda: not alive(status["pid"]), timeout=20, what="the orphaned worker to exit")
        wait_for(lambda: not alive(status["server_pid"]), timeout=10, what="its server to die")
    finally:
        if driver.poll() is None:
            os.killpg(driver.pid, signal.SIGKILL)
    before = statuses(out)
    finished_before = sorted(i for i, s in before.items() if s.get("state") == "done")
    unfinished = sorted(i for i, s in before.items() if s.get("state") != "done")
    assert finished_before and case_id in unfinished

    code, output = run_sweep(spec, out, cache_dir, "--workers", "1")
    assert code == 0, output
    assert f"{len(finished_before)} finished before" in output and f"{len(unfinished)} to run" in output
    report = json.loads((out / "report.json").read_text())
    assert sorted(report["ran"]) == unfinished and sorted(report["skipped"]) == finished_before
    r = results(out, case_id)
    assert r["attempts"] == 2 and r["resumed_from_step"] >= status["checkpoint"]["step"]
    for i in reference:
        assert results(out, i)["state_hash"] == reference[i]["state_hash"], i


def test_a_refused_scene_fails_its_case_and_the_sweep_says_which(tmp_path, cache_dir):
    spec = write_spec(tmp_path, steady_spec(axes={"grid": {"grains.d_min": [0.8, 1.5]}}, seeds=1))
    code, output = run_sweep(spec, tmp_path / "out", cache_dir, "--workers", "1")
    assert code == 1
    states = statuses(tmp_path / "out")
    failed = [i for i, s in states.items() if s["state"] == "failed"]
    assert len(failed) == 1 and sum(s["state"] == "done" for s in states.values()) == 1
    assert "grains.d_min" in states[failed[0]]["error"] and "1.5" in states[failed[0]]["error"]
    assert "1 cases failed" in output and failed[0] in output
    status_code = subprocess.run([sys.executable, "-m", "gouge", "sweep", "status", str(tmp_path / "out")],
                                 env=environment(cache_dir), capture_output=True, text=True)
    assert status_code.returncode == 1 and "1 done, 1 failed" in status_code.stdout


@pytest.mark.parametrize("limits, message", [
    ({"wall_time_s": 3.0}, "wall-time limit: "),
    ({"memory_mb": 1.0}, "memory limit: server RSS "),  # any server is above 1 MB
])
def test_a_case_past_its_limits_is_stopped_and_failed(tmp_path, cache_dir, limits, message):
    spec = steady_spec(hold=1e6, seeds=1, limits=limits)
    t0 = time.monotonic()
    report = sweep.run(spec, tmp_path, sweep.Cluster(workers=1), progress=False, figures=False,
                       cache=str(cache_dir), printer=lambda line: None)
    assert time.monotonic() - t0 < 120
    (case_id, error), = report.failed.items()
    key, value = next(iter(limits.items()))
    assert error.startswith(message) and f"limits.{key} = {value:g}" in error, error
    server_pid = statuses(tmp_path)[case_id].get("server_pid")
    assert server_pid is None or not alive(server_pid)


def make_certificates(folder):
    """A CA and one certificate it signed for 127.0.0.1 (openssl), as Dask's
    TLS wants them: (ca, cert, key) paths."""
    folder.mkdir()
    run = lambda *a: subprocess.run(["openssl", *a], cwd=folder, check=True, capture_output=True)
    run("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem",
        "-days", "1", "-subj", "/CN=gouge-test-ca")
    run("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "key.pem", "-out", "node.csr",
        "-subj", "/CN=127.0.0.1")
    (folder / "san.ext").write_text("subjectAltName=IP:127.0.0.1\n")
    run("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial",
        "-out", "cert.pem", "-days", "1", "-extfile", "san.ext")
    return [str(folder / n) for n in ("ca.pem", "cert.pem", "key.pem")]


def dask_command(role):
    """The real dask-scheduler / dask-worker programs (Debian's, on PATH; the
    workers import gouge through PYTHONPATH), else the same through this Python."""
    program = shutil.which(f"dask-{role}")
    return [program] if program else [sys.executable, "-m", f"distributed.cli.dask_{role}"]


@pytest.fixture(params=["tcp", "tls"])
def external_cluster(request, tmp_path, cache_dir):
    """A dask-scheduler and two dask-worker processes on 127.0.0.1, plain or
    with TLS between all of them; yields (scheduler file, worker processes,
    the sweep's TLS arguments)."""
    scheduler_file = tmp_path / "scheduler.json"
    env = environment(cache_dir)
    tls, tls_args = [], []
    if request.param == "tls":
        ca, cert, key = make_certificates(tmp_path / "tls")
        tls = ["--tls-ca-file", ca, "--tls-cert", cert, "--tls-key", key]
        tls_args = ["--tls-ca-file", ca, "--tls-cert", cert, "--tls-key", key]
    scheduler = [*dask_command("scheduler"), "--host", "127.0.0.1", "--port", "0",
                 "--no-dashboard", "--scheduler-file", str(scheduler_file), *tls]
    if tls:
        scheduler += ["--protocol", "tls"]
    procs = [subprocess.Popen(scheduler, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        wait_for(scheduler_file.exists, timeout=60, what="the scheduler file")
        for _ in range(2):
            procs.append(subprocess.Popen(
                [*dask_command("worker"), "--scheduler-file", str(scheduler_file),
                 "--nthreads", "1", "--nworkers", "1", "--no-dashboard", "--no-nanny",
                 "--local-directory", str(tmp_path / "workers"), *tls],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        wait_for(lambda: _workers(scheduler_file, tls) == 2, timeout=60, what="two workers")
        yield scheduler_file, procs[1:], tls_args
    finally:
        for p in reversed(procs):
            p.kill()
            p.wait()


def _workers(scheduler_file, tls) -> int:
    from distributed import Client
    from distributed.security import Security

    security = Security(tls_ca_file=tls[1], tls_client_cert=tls[3], tls_client_key=tls[5],
                        require_encryption=True) if tls else None
    with Client(scheduler_file=str(scheduler_file), timeout=30, security=security) as c:
        return len(c.scheduler_info()["workers"])


def test_a_sweep_on_a_separately_started_scheduler_and_two_workers(tmp_path, cache_dir, external_cluster):
    scheduler_file, workers, tls_args = external_cluster
    spec = write_spec(tmp_path, steady_spec(hold=1500.0, seeds=4))
    code, output = run_sweep(spec, tmp_path / "out", cache_dir, "--scheduler-file", str(scheduler_file),
                             *tls_args)
    assert code == 0, output
    states = statuses(tmp_path / "out")
    assert [s["state"] for s in states.values()] == ["done"] * 4
    assert {s["pid"] for s in states.values()} == {w.pid for w in workers}  # both workers took cases


@pytest.mark.parametrize("external_cluster", ["tcp"], indirect=True)
def test_a_case_whose_driver_is_gone_stops_its_server_on_a_running_cluster(tmp_path, cache_dir,
                                                                             external_cluster):
    """Dask cannot stop a running task; the case notices it was cancelled,
    stops its server and is left to be resumed."""
    scheduler_file, workers, _ = external_cluster
    spec = write_spec(tmp_path, steady_spec(hold=1e6, seeds=1))
    out = tmp_path / "out"
    driver = start_sweep(spec, out, cache_dir, "--scheduler-file", str(scheduler_file))
    try:
        case_id, status = wait_for(lambda: running_with_checkpoint(out), what="a running case")
    finally:
        os.killpg(driver.pid, signal.SIGKILL)
        driver.wait()
    wait_for(lambda: not alive(status["server_pid"]), timeout=60, what="the cancelled case's server to stop")
    final = wait_for(lambda: statuses(out)[case_id] if statuses(out)[case_id]["state"] != "running" else None,
                     timeout=30, what="the case to record its end")
    assert final["state"] == "interrupted" and final["error"].startswith("cancelled")
    assert all(w.poll() is None for w in workers)  # the workers themselves go on


def test_the_loop_and_shut_in_protocols_report_their_scalars(tmp_path, cache_dir):
    """Setup B on the quick wet layer and a shut-in, as sweep cases: the
    scalars are those of the protocols' own results."""
    from gouge.protocols.loop import QUICK_WET_SCENE

    # Steps of 0.02 sigma_n: with 0.04 the first step down from failure already arrests, leaving no
    # sliding branch to score.
    settings = dict(setup="B", step_fraction=0.02, hold=300.0, max_hold=1200.0, sample_every=25.0,
                    window=150.0, failure_hold=600.0, settle_max=3000.0, preload_ramp=150.0,
                    profile_every=400)
    loop = {"name": "loop", "scene": QUICK_WET_SCENE, "protocol": {"name": "loop", "settings": settings}}
    report = sweep.run(loop, tmp_path / "loop", sweep.Cluster(workers=1), progress=False, figures=False,
                       cache=str(cache_dir), printer=lambda line: None)
    assert report.ok, report.failed
    r = results(tmp_path / "loop", report.ran[0])
    s = r["scalars"]
    assert s["mu_static"] == r["mu_static"][0] and s["mu_kinetic"] == r["mu_kinetic"][0]
    assert s["delta_mu"] == pytest.approx(s["mu_static"] - s["mu_kinetic"], abs=1e-12)
    assert s["failed"] == 1.0 and s["failure_delay_t0"] == r["failure"]["failure_delay_t0"]
    sliding = [x["porosity"] for x in r["steps"] if x["branch"] == 3 and x["cycle"] == 0]
    assert s["porosity_sliding_down"] == pytest.approx(float(np.mean(sliding)), rel=1e-12)
    # Scored again from results.json alone (as after an analysis change): the same scalars.
    from gouge.sweep.tables import rescore
    path = tmp_path / "loop" / "cases" / report.ran[0] / "results.json"
    stale = dict(r, scalars={"mu_static": -1.0})
    path.write_text(json.dumps(stale))
    assert rescore(tmp_path / "loop") == 1
    assert results(tmp_path / "loop", report.ran[0])["scalars"] == s

    shut = {"name": "shut", "scene": QUICK_WET_SCENE,
            "protocol": {"name": "shut_in", "settings": {"trigger": {"velocity_above": 1e-3}, "step_over_sigma_n": 0.1,
                                                          "hold": 300.0, "sample_every": 25.0, "arrest_window": 150.0,
                                                          "max_after": 3000.0}}}
    report = sweep.run(shut, tmp_path / "shut", sweep.Cluster(workers=1), progress=False, figures=False,
                       cache=str(cache_dir), printer=lambda line: None)
    assert report.ok, report.failed
    r = results(tmp_path / "shut", report.ran[0])
    assert r["scalars"]["triggered"] == float(r["triggered"]) == 1.0
    assert r["scalars"]["slip_after_shut_in_d"] == r["slip_after_shut_in"]
    assert r["scalars"]["trigger_p_inj_E"] == r["trigger_p_inj"]
