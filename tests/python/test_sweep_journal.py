"""The journal that lets a case resume: calls recorded with their replies,
checkpoints taken when the server is idle, replay up to the checkpoint and
live after it, refusals replayed as refusals, divergence detected."""
import pytest

from gouge import Server
from gouge.errors import GougeError, ServerError
from gouge.sweep import journal


@pytest.fixture
def client(scene_file, cache_dir, tmp_path):
    """A server working in tmp_path, where the journal asks for its checkpoints
    by name, as a sweep's server works in its case folder."""
    with Server(scene=scene_file, cache=cache_dir, run_file=tmp_path / "run.h5", cwd=tmp_path) as s, \
            s.client() as c:
        yield c


def protocol(c, tau):
    """A few calls, one refused."""
    c.set_load(tau=tau)
    c.run(duration=20.0)
    try:
        c.set_load(sigma_n=-1.0)
    except ServerError as e:
        refused = e.field
    c.run(duration=20.0)
    return refused, c.query()


def test_replay_answers_from_the_journal_then_goes_live(client, tmp_path, scene_file, cache_dir):
    recorder = journal.JournaledClient(client, tmp_path, checkpoint_every=0.0)
    refused, state = protocol(recorder, 3e-4)
    recorder.close()
    point = journal.read_resume_point(tmp_path)
    # The last checkpoint follows the last call (the server is idle after each).
    assert point.calls == recorder.calls == 5 and point.step == state.step
    assert point.state_hash == state.state_hash
    assert (tmp_path / point.checkpoint).exists()
    assert not (tmp_path / f"checkpoint-{int(point.checkpoint.split('-')[1].split('.')[0]) - 2}.state").exists()

    # Resume from the checkpoint before the last call: replay 4, then live.
    records = journal.read_records(tmp_path, point)
    earlier = journal.ResumePoint(4, 0, point.checkpoint, point.state_hash, point.step, point.time)
    assert len(journal.read_records(tmp_path, earlier)) == 4
    with Server(restore=tmp_path / point.checkpoint, cache=cache_dir, cwd=tmp_path) as s, s.client() as live:
        replayer = journal.JournaledClient(live, tmp_path, 1e9, records, point)
        refused_again, state_again = protocol(replayer, 3e-4)
        assert replayer.replayed == 5 and not replayer.replaying
        assert refused_again == refused == "set_load.sigma_n"
        assert state_again == state
        replayer.run(duration=10.0)  # past the journal: live
        assert live.query().step > state.step
        replayer.close()


def test_a_protocol_that_calls_differently_on_replay_is_caught(client, tmp_path):
    recorder = journal.JournaledClient(client, tmp_path, checkpoint_every=0.0)
    protocol(recorder, 3e-4)
    recorder.close()
    point = journal.read_resume_point(tmp_path)
    replayer = journal.JournaledClient(client, tmp_path, 1e9, journal.read_records(tmp_path, point), point)
    with pytest.raises(journal.JournalDiverged, match=r"call 0 was set_load\(\)\[\('tau', 0.0003\)\]"):
        protocol(replayer, 3.5e-4)
    replayer.close()


def test_calls_a_sweep_protocol_must_not_make_are_refused(client, tmp_path):
    wrapped = journal.JournaledClient(client, tmp_path, checkpoint_every=1e9)
    for name in ("stream", "shutdown"):
        with pytest.raises(GougeError, match=f"Client.{name}\\(\\) is not available"):
            getattr(wrapped, name)
    for name in ("checkpoint", "restore"):
        with pytest.raises(GougeError, match="checkpoint-N.state are the sweep's own"):
            getattr(wrapped, name)("checkpoint-3.state")
    wrapped.close()


def test_a_protocol_branch_point_replays_and_goes_on_live(client, tmp_path, scene_file, cache_dir):
    # A protocol that checkpoints a branch point, runs on, then restores it.
    # Interrupted before the restore, it resumes: the calls up to there are
    # answered from the journal, and the live restore finds the branch file
    # the first attempt wrote. The end state is the uninterrupted run's.
    def branching(c, interrupted=False):
        c.set_load(tau=3e-4)
        c.run(duration=10.0)
        at_branch = c.checkpoint("branch.state")
        c.run(duration=10.0)
        if interrupted:
            return None
        assert c.restore("branch.state") == at_branch
        c.run(duration=10.0)
        return c.query()

    whole = tmp_path / "whole"
    whole.mkdir()
    with Server(scene=scene_file, cache=cache_dir, run_file=whole / "run.h5", cwd=whole) as s, s.client() as c:
        uninterrupted = branching(journal.JournaledClient(c, whole, checkpoint_every=1e9))

    recorder = journal.JournaledClient(client, tmp_path, checkpoint_every=0.0)
    branching(recorder, interrupted=True)
    recorder.close()
    point = journal.read_resume_point(tmp_path)
    assert point.calls == 4 and (tmp_path / "branch.state").exists()
    with Server(restore=tmp_path / point.checkpoint, cache=cache_dir, cwd=tmp_path,
                run_file=tmp_path / "again.h5") as s, s.client() as live:
        replayer = journal.JournaledClient(live, tmp_path, 1e9, journal.read_records(tmp_path, point), point)
        resumed = branching(replayer)
        assert replayer.replayed == 4 and replayer.calls == 7
        replayer.close()
    assert resumed.state_hash == uninterrupted.state_hash and resumed.step == uninterrupted.step
