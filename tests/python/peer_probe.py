"""A client that sends Snapshot requests and never reads a reply: what it
costs the server. Used by tests/python/test_greedy_peer.py; `python
tests/python/peer_probe.py [--scene dry-1k] [--requests 8000]` prints the
figure of docs/deploy.md."""
import argparse
import time

import zmq

from gouge.wire import PROTOCOL_VERSION, pb
from load_measures import rss_kib


def unread_snapshots(server, requests):
    """RSS [KiB] before, with the peer still connected, and after it left."""
    before = rss_kib(server.pid)
    sock = zmq.Context.instance().socket(zmq.DEALER)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVHWM, 1)  # it reads nothing
    sock.connect(server.endpoint)
    for k in range(requests):
        r = pb.Request(protocol=PROTOCOL_VERSION, request_id=k + 1, snapshot=pb.SnapshotRequest())
        sock.send_multipart([b"", r.SerializeToString()])
    time.sleep(3)
    during = rss_kib(server.pid)
    sock.close()
    time.sleep(2)
    return before, during, rss_kib(server.pid)


def main():
    import json
    import tempfile
    from pathlib import Path

    from gouge import Server
    p = argparse.ArgumentParser()
    p.add_argument("--scene", default=None)
    p.add_argument("--requests", type=int, default=8000)
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        scene = a.scene
        if scene is None:
            scene = Path(tmp) / "scene.json"
            scene.write_text(json.dumps({"name": "probe", "grains": {"interior": 300, "aspect": 2.0,
                                                                     "seed": 3}}))
        with Server(scene=scene) as s, s.client() as c:
            c.run(steps=100)
            before, during, after = unread_snapshots(s, a.requests)
    print(f"{a.requests} unread Snapshot requests: RSS {before / 1024:.1f} MB before, "
          f"{during / 1024:.1f} MB with the peer connected, {after / 1024:.1f} MB after it left")


if __name__ == "__main__":
    main()
