"""A server takes at most --max-peers command connections at once: the next
client is refused at its handshake with a message that says so, the others
go on, and a place freed is taken again (docs/deploy.md, "Greedy peers")."""
import time

import pytest

from gouge import Server
from gouge.errors import HandshakeRefused


def _take_a_place(server, seconds):
    """A new client served, retrying refusals, within `seconds`."""
    deadline = time.monotonic() + seconds
    while True:
        try:
            client = server.client(timeout=5)
            assert client.query().step == 0
            return client
        except HandshakeRefused:
            client.close()
            assert time.monotonic() < deadline, "a freed place was not taken again"
            time.sleep(0.1)


def test_a_client_past_max_peers_is_refused_and_the_others_go_on(scene_file, cache_dir):
    with Server(scene=scene_file, cache=cache_dir, args=["--max-peers", "4"]) as server:
        clients = [server.client(timeout=5) for _ in range(4)]
        for c in clients:
            c.query()
        # Several rounds: the count once lost a place to a refused client's
        # retries about one round in three, and the server then stayed full.
        for _ in range(6):
            with server.client(timeout=5) as extra:
                with pytest.raises(HandshakeRefused) as refused:
                    extra.query()
            assert refused.value.reason == "too_many_peers"
            assert "--max-peers" in str(refused.value)
            for c in clients:
                assert c.query().step == 0  # the four are served on
            clients.pop().close()
            clients.append(_take_a_place(server, 5))  # once the server has seen it close
        for c in clients:
            c.close()


def test_max_peers_out_of_range_is_refused_by_name(scene_file, cache_dir):
    import subprocess
    from gouge.server import find_server_binary
    out = subprocess.run([str(find_server_binary()), "--scene", str(scene_file), "--max-peers", "0"],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 2
    assert "--max-peers 0: expected an integer from 1 to 100000" in out.stderr
