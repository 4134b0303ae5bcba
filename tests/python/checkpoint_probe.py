"""Offers a running server damaged and crafted checkpoints and counts what
happens: refused with an error reply, accepted, or the server gone. After
each, the server must answer a Query with the state it had. Prints the
figures of docs/deploy.md:

    build/venv/bin/python tests/python/checkpoint_probe.py [--scene dry-1k] [--flips 300]
"""
import argparse
import json
import random
import struct
import tempfile
from pathlib import Path

from gouge import Server
from gouge.errors import GougeError

SMALL = {"name": "probe-small", "grains": {"interior": 300, "aspect": 2.0, "seed": 3},
         "integration": {"c_dt": 0.2}}


def fnv1a64(data: bytes) -> int:
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def records(data: bytes):
    """[(name, element, bytes)] of a GOUGEST2 file, the checksum left out."""
    out, at = [], 8
    while at < len(data):
        (n,) = struct.unpack_from("<I", data, at)
        name = data[at + 4:at + 4 + n].decode()
        element, count = struct.unpack_from("<IQ", data, at + 4 + n)
        body = data[at + 16 + n:at + 16 + n + element * count]
        at += 16 + n + element * count
        if name != "checksum":
            out.append([name, element, bytearray(body)])
    return out


def sealed(recs) -> bytes:
    """The records as a file with a valid checksum (what a crafting attacker writes)."""
    out = bytearray(b"GOUGEST2")
    for name, element, body in recs:
        out += struct.pack("<I", len(name)) + name.encode() + struct.pack("<IQ", element, len(body) // element) + body
    total = fnv1a64(bytes(out))
    out += struct.pack("<I", 8) + b"checksum" + struct.pack("<IQQ", 8, 1, total)
    return bytes(out)


def crafted(good: bytes):
    def edit(name, fmt, index, value):
        recs = records(good)
        for r in recs:
            if r[0] == name:
                struct.pack_into(fmt, r[2], index * struct.calcsize(fmt), value)
        return sealed(recs)

    def short(name, keep):
        recs = records(good)
        for r in recs:
            if r[0] == name:
                del r[2][keep * r[1]:]
        return sealed(recs)

    raw = bytearray(good)
    struct.pack_into("<Q", raw, 8 + 4 + 5 + 4, 1 << 31)  # the first record claims 2 GiB
    return {
        "neighbour index 1e6": edit("neighbours.partner", "<i", 3, 10**6),
        "short radius column": short("grains.radius", 10),
        "NaN radius": edit("grains.radius", "<d", 5, float("nan")),
        "negative mass": edit("grains.mass", "<d", 0, -1.0),
        "interior count 1e6": edit("grains.n_interior", "<i", 0, 10**6),
        "count of 2^31 elements": bytes(raw),
    }


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scene", default=None, help="a built-in scene (default: 300 grains)")
    p.add_argument("--flips", type=int, default=300)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    rng = random.Random(a.seed)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scene = a.scene
        if scene is None:
            scene = tmp / "scene.json"
            scene.write_text(json.dumps(SMALL))
        wet = tmp / "wet.json"
        wet.write_text(json.dumps(dict(SMALL, name="probe-wet", fluid={})))
        with Server(scene=wet, run_file=tmp / "wet.h5") as s, s.client() as c:
            c.run(steps=100)
            c.checkpoint("wet.state")
        (tmp / "data").mkdir()
        (tmp / "wet.state").rename(tmp / "data" / "wet.state")
        with Server(scene=scene, run_file=tmp / "run.h5", data_dir=tmp / "data") as s, \
                s.client(timeout=30) as c:
            c.run(steps=500)
            c.checkpoint("good.state")
            good = (tmp / "data" / "good.state").read_bytes()
            before = c.query().state_hash
            counts = {"refused": 0, "accepted": 0, "server gone": 0, "state changed": 0}

            def offer(data: bytes):
                (tmp / "data" / "bad.state").write_bytes(data)
                try:
                    c.restore("bad.state")
                    counts["accepted"] += 1
                    return "accepted"
                except GougeError as e:
                    if s.process.poll() is not None:
                        counts["server gone"] += 1
                        raise SystemExit(f"server gone: {e}")
                    counts["refused"] += 1
                    if c.query().state_hash != before:
                        counts["state changed"] += 1
                    return str(e)

            for _ in range(a.flips):
                bad = bytearray(good)
                bit = rng.randrange(len(bad) * 8)
                bad[bit // 8] ^= 1 << (bit % 8)
                offer(bytes(bad))
            print(f"{a.flips} single-bit flips of a {len(good)}-byte checkpoint: {counts}")
            counts.update({k: 0 for k in counts})
            cuts = sorted(rng.sample(range(len(good)), 100))
            for n in cuts:
                offer(good[:n])
            print(f"100 truncations: {counts}")
            for what, data in crafted(good).items():
                print(f"crafted, {what}: {offer(data)}")
            (tmp / "data" / "bad.state").write_bytes((tmp / "data" / "wet.state").read_bytes())
            print(f"a wet checkpoint of another scene: {offer((tmp / 'data' / 'wet.state').read_bytes())}")
            print(f"server alive: {s.process.poll() is None}; state unchanged: "
                  f"{c.query().state_hash == before}")


if __name__ == "__main__":
    main()
