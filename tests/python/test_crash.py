"""Crash safety, measured: 20 SIGKILLs at random moments of a recording run
with load changes (figures: docs/deploy.md, docs/performance.md)."""
from crash_measures import kill_many

FLUSH_SECONDS = 0.5


def test_twenty_sigkills_leave_files_that_open_and_replay_bit_for_bit(scene_file, cache_dir, tmp_path):
    results = kill_many(scene_file, cache_dir, tmp_path, kills=20, flush_seconds=FLUSH_SECONDS)
    for r in results:
        # Opened with h5py (kill_many reads every file), rows every 10 steps.
        assert r["regular"], r
        # The count names only rows every column holds (the writer raises it
        # after flushing them); the columns may run past it.
        assert r["counted_rows"] <= r["shortest_column"], r
        # At most one flush interval lost, plus the time the last burst
        # takes to write on a busy machine.
        assert r["lost_s"] < FLUSH_SECONDS + 0.5, r
        assert r["replay_ok"], r["replay"]
    # Most kills came after at least one flush, so most replays compared rows.
    assert sum(r["series_rows"] > 0 for r in results) >= 15, results
    print("lost [s]:", sorted(round(r["lost_s"], 2) for r in results))
