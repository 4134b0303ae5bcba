"""A restart never wipes the run file: a server started with --run-file on an
existing file keeps it (renamed RUN.N.h5, its rows intact) and says so in its
log and in Info; only --overwrite-run-file replaces it, and says that."""
import h5py

from gouge import Server
from gouge.wire import pb


def series_rows(path):
    with h5py.File(path, "r") as f:
        return len(f["series/step"])


def run_previous(client):
    return client.request(info=pb.InfoRequest()).info.run_file_previous


def test_a_second_server_keeps_the_first_run_file(scene_file, cache_dir, tmp_path):
    run = tmp_path / "run.h5"
    with Server(scene=scene_file, cache=cache_dir, run_file=run, flush_seconds=0.2) as s:
        with s.client() as c:
            assert run_previous(c) == ""
            c.run(steps=1500)
    first_rows = series_rows(run)
    assert first_rows >= 15
    first_bytes = run.read_bytes()

    with Server(scene=scene_file, cache=cache_dir, run_file=run, flush_seconds=0.2) as s:
        with s.client() as c:
            kept = tmp_path / "run.1.h5"
            assert run_previous(c) == f"kept as {kept}"
            c.run(steps=200)
        log = s.log()
    assert f"run file {run} existed: kept as {kept}" in log
    assert kept.read_bytes() == first_bytes  # the earlier record, byte for byte
    assert series_rows(kept) == first_rows
    with h5py.File(run, "r") as f:
        assert f.attrs["previous_run_file"] == str(kept)
        assert len(f["series/step"]) < first_rows  # a new record, not an append


def test_overwrite_takes_the_explicit_flag_and_is_reported(scene_file, cache_dir, tmp_path):
    run = tmp_path / "run.h5"
    with Server(scene=scene_file, cache=cache_dir, run_file=run, flush_seconds=0.2) as s:
        with s.client() as c:
            c.run(steps=1500)
    with Server(scene=scene_file, cache=cache_dir, run_file=run, flush_seconds=0.2,
                args=["--overwrite-run-file"]) as s:
        with s.client() as c:
            assert run_previous(c) == "overwritten"
        log = s.log()
    assert "existed: overwritten (--overwrite-run-file)" in log
    assert not (tmp_path / "run.1.h5").exists()
    assert series_rows(run) <= 1
