"""studies/run-lane.sh and studies/pack-under-way.sh (studies/README.md), run
as documented on a copy of the repository's layout holding a tiny spec: a
lane runs its studies in order into studies/FOLDER, resumes a folder from
its under-way archive (its finished cases are skipped), packs each study
when it ends, refuses to start without a server, and the packer commits the
under-way archives and nothing else."""
import json
import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from gouge.server import find_server_binary
from gouge.sweep.archive import Archive
from sweep_support import ROOT, environment, steady_spec

SCRIPTS = ("run-lane.sh", "pack-under-way.sh")


@pytest.fixture
def layout(tmp_path):
    """A folder laid out as the repository: the two scripts in studies/, a
    tiny spec in experiments/, the venv reached through build/."""
    root = tmp_path / "repo"
    (root / "studies" / "queue").mkdir(parents=True)
    (root / "experiments").mkdir()
    for name in SCRIPTS:
        shutil.copy(ROOT / "studies" / name, root / "studies" / name)
    (root / "build").symlink_to(ROOT / "build", target_is_directory=True)
    spec = steady_spec(hold=300.0, taus=(0.4,), seeds=2)
    (root / "experiments" / "tiny.json").write_text(json.dumps(spec))
    (root / "studies" / "queue" / "lane.txt").write_text(
        "# a comment line, then one study\n\ntiny   tiny-study\n")
    return root


def _env(tmp_path, server=True) -> dict:
    env = environment(tmp_path / "cache")
    env.pop("GOUGE_SERVER", None)
    if server:
        env["GOUGE_SERVER"] = str(find_server_binary())
    return env


def _run_lane(root: Path, env: dict, timeout=300):
    return subprocess.run(["bash", str(root / "studies" / "run-lane.sh"), "0",
                           str(root / "studies" / "queue" / "lane.txt")],
                          env=env, capture_output=True, text=True, timeout=timeout)


def _archive_cases(path: Path) -> dict:
    """id -> state of the archive's cases."""
    return {r["id"]: r["state"] for records in Archive(path).cases.values() for r in records}


def _case_records(path: Path) -> list:
    return [r for records in Archive(path).cases.values() for r in records]


def test_a_lane_runs_its_study_and_packs_it(layout, tmp_path):
    result = _run_lane(layout, _env(tmp_path))
    assert result.returncode == 0, result.stderr
    archive = layout / "studies" / "under-way" / "tiny-study.jsonl.gz"
    cases = _archive_cases(archive)
    assert len(cases) == 2 and set(cases.values()) == {"done"}, cases
    assert "start tiny into studies/tiny-study" in result.stdout
    assert "end tiny (exit 0)" in result.stdout


def test_a_lane_reports_a_sweep_that_failed_and_goes_on(layout, tmp_path):
    # A spec the sweep refuses (an unknown protocol): its exit status is
    # reported, and the lane goes on to the next study.
    (layout / "experiments" / "bad.json").write_text(json.dumps(
        {"name": "bad", "scene": {"name": "sweep-tiny"}, "protocol": {"name": "no-such-protocol"}}))
    (layout / "studies" / "queue" / "lane.txt").write_text("bad bad-study\ntiny tiny-study\n")
    result = _run_lane(layout, _env(tmp_path))
    assert result.returncode == 0
    failed = next(line for line in result.stdout.splitlines() if " end bad " in line)
    assert "(exit 0)" not in failed and "(exit " in failed
    assert "end tiny (exit 0)" in result.stdout


def test_a_lane_resumes_from_the_under_way_archive(layout, tmp_path):
    env = _env(tmp_path)
    assert _run_lane(layout, env).returncode == 0
    archive = layout / "studies" / "under-way" / "tiny-study.jsonl.gz"
    first = _case_records(archive)
    shutil.rmtree(layout / "studies" / "tiny-study")     # the machine is lost; the archive is not
    again = _run_lane(layout, env)
    assert again.returncode == 0, again.stderr
    assert "unpacked 2 cases" in again.stdout
    assert "2 finished before" in again.stdout + again.stderr
    # Nothing ran again: the cases are the same bytes (the sweep's report now
    # lists them as skipped, which is what this run of the sweep did).
    assert _case_records(archive) == first


def test_a_lane_without_a_server_is_refused(layout, tmp_path):
    result = _run_lane(layout, _env(tmp_path, server=False))
    assert result.returncode == 2
    assert "GOUGE_SERVER must name the frozen build's gouge-server" in result.stderr
    assert not (layout / "studies" / "tiny-study").exists()


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(root), *args], check=True, capture_output=True,
                          text=True).stdout


def test_the_packer_commits_the_under_way_archives_alone(layout, tmp_path):
    env = _env(tmp_path)
    assert _run_lane(layout, env).returncode == 0
    shutil.rmtree(layout / "studies" / "under-way")     # packed again by the packer below
    _git(layout, "init", "-q")
    _git(layout, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "--allow-empty", "-m", "start")
    (layout / "notes.txt").write_text("staged, not the packer's to commit\n")
    _git(layout, "add", "notes.txt")
    env.update(GIT_AUTHOR_NAME="t", GIT_AUTHOR_EMAIL="t@t", GIT_COMMITTER_NAME="t", GIT_COMMITTER_EMAIL="t@t")
    packer = subprocess.Popen(["bash", str(layout / "studies" / "pack-under-way.sh"), "--period", "1"],
                              env=env, start_new_session=True)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and _git(layout, "rev-list", "--count", "HEAD").strip() == "1":
            time.sleep(0.5)
    finally:
        os.killpg(packer.pid, 15)
        packer.wait(timeout=30)
    committed = _git(layout, "show", "--name-only", "--format=", "HEAD").split()
    assert committed == ["studies/under-way/tiny-study.jsonl.gz"]
    assert "notes.txt" in _git(layout, "diff", "--cached", "--name-only")
    assert len(_archive_cases(layout / "studies" / "under-way" / "tiny-study.jsonl.gz")) == 2
