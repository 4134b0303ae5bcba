"""A peer that never reads its replies costs the server at most its
per-peer reply queue (256 replies), not one reply per request: 8,000 unread
Snapshot requests used to grow it by hundreds of MB."""
from peer_probe import unread_snapshots


def test_unread_replies_do_not_pile_up(server, client):
    client.run(steps=100)
    before, during, after = unread_snapshots(server, 8000)
    assert during - before < 30 * 1024, (before, during)  # KiB
    assert after - before < 30 * 1024, (before, after)
    assert client.query().step >= 100  # and the server still answers
