"""Client.wait() on a server that tells a run's end (Info.capabilities
"query.after_run"): one Query per wait, answered at the end with the state
the run ended in; against a server without it, the old polling, with the same
result."""
import pytest

from gouge.errors import ServerTimeout


def _counting(client):
    sent = []
    real = client.request

    def request(timeout=None, **command):
        sent.append(command)
        return real(timeout=timeout, **command)

    client.request = request
    return sent


def test_a_run_is_waited_for_with_one_query(client):
    assert "query.after_run" in client.info().capabilities
    sent = _counting(client)
    result = client.run(duration=400.0)
    queries = [c["query"] for c in sent if "query" in c]
    assert len(queries) == 1, queries
    assert queries[0].after_run == result.run_id and 1 <= queries[0].wait_ms <= 60000
    q = client.query()
    assert q.step == result.end_step and q.status.last_finished == result.run_id


def test_without_the_capability_the_client_polls_to_the_same_end(client, server):
    told = client.run(duration=200.0)
    client.info()
    client._info.capabilities.remove("query.after_run")
    sent = _counting(client)
    polled = client.run(duration=200.0)
    assert all(c["query"].after_run == 0 for c in sent if "query" in c)
    assert polled.end_step - polled.start_step == told.end_step - told.start_step


def test_a_wait_longer_than_the_servers_hold_asks_again(client):
    # A hold of 50 ms a Query: a run of a few hundred ms is waited for in
    # several, and still ends where it ends.
    client._WAIT_FOR_END = 0.05
    sent = _counting(client)
    result = client.run(duration=3000.0)
    assert len([c for c in sent if "query" in c]) >= 2
    assert client.query().step == result.end_step


def test_the_wall_time_limit_still_holds(client):
    with pytest.raises(ServerTimeout, match="still going"):
        client.run(duration=1e9, timeout=0.3)
    client.stop()
