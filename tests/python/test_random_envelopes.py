"""10,000 well-formed requests whose fields hold random values (not random
bytes: every one parses): each gets a reply — done, or refused with an error
naming a field — and a refused one leaves the state hash where it was.

Values are drawn from what breaks validators: nan, ±inf, 0, negative,
denormal, huge, in-range; names with '..', absolute paths and NUL; enums out
of range; a few stop conditions. Shutdown is left out (it would end the
test); Run gets Stop right after, so that the state moves only when a
command was accepted.
"""
import math
import random

from gouge.wire import PROTOCOL_VERSION, pb
from google.protobuf.descriptor import FieldDescriptor as F

DOUBLES = [math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, -1.0, 1e300, -1e300, 1e-4, 3e-4,
           1e-3, 2e-3, 0.5, 10.0, 1e12, 1e13]
INTS = [0, 1, -1, 2, 50, 10_000, 10_001, 2**31 - 1, -2**31, 2**40, 2**40 + 1, 2**62]
STRINGS = ["", "a.state", "../x.state", "/etc/passwd", "sub/../../x", "a\x00b", ".", "run.h5",
           "observables", "profiles", "x" * 2000, "ok/nested.state", "\u00e9t\u00e9"]
COMMANDS = [f for f in pb.Request.DESCRIPTOR.oneofs_by_name["command"].fields if f.name != "shutdown"]


def _value(rng, field):
    t = field.type
    if t in (F.TYPE_DOUBLE, F.TYPE_FLOAT):
        return rng.choice(DOUBLES) * (rng.uniform(0.5, 1.5) if rng.random() < 0.3 else 1.0)
    if t in (F.TYPE_INT64, F.TYPE_SINT64, F.TYPE_SFIXED64):
        return rng.choice(INTS)
    if t in (F.TYPE_INT32, F.TYPE_SINT32, F.TYPE_SFIXED32):
        return max(-2**31, min(2**31 - 1, rng.choice(INTS)))
    if t in (F.TYPE_UINT64, F.TYPE_FIXED64):
        return abs(rng.choice(INTS))
    if t in (F.TYPE_UINT32, F.TYPE_FIXED32):
        return min(2**32 - 1, abs(rng.choice(INTS)))
    if t == F.TYPE_BOOL:
        return rng.random() < 0.5
    if t == F.TYPE_STRING:
        return rng.choice(STRINGS)
    if t == F.TYPE_ENUM:
        return rng.choice([v.number for v in field.enum_type.values] + [-1, 99])
    raise AssertionError(f"no generator for {field.full_name}")


def _fill(rng, message, depth=0):
    for field in message.DESCRIPTOR.fields:
        if rng.random() < 0.4:
            continue  # left unset
        if field.label == F.LABEL_REPEATED:
            for _ in range(rng.randint(0, 3)):
                if field.type == F.TYPE_MESSAGE:
                    _fill(rng, getattr(message, field.name).add(), depth + 1)
                else:
                    getattr(message, field.name).append(_value(rng, field))
        elif field.type == F.TYPE_MESSAGE:
            if depth < 2:
                _fill(rng, getattr(message, field.name), depth + 1)
        else:
            setattr(message, field.name, _value(rng, field))


def random_request(rng, request_id):
    request = pb.Request(protocol=PROTOCOL_VERSION, request_id=request_id)
    command = rng.choice(COMMANDS)
    getattr(request, command.name).SetInParent()
    _fill(rng, getattr(request, command.name))
    if command.name == "query" and 20 < request.query.wait_ms <= 60000:
        # A Query waiting for a run that does not end is held for its
        # wait_ms, as it should be: kept short here so that 10,000 requests
        # stay quick (tests/service/query_view_test.cpp holds long ones).
        request.query.wait_ms = 20
    return request, command.name


def test_ten_thousand_random_envelopes(client):
    rng = random.Random(20261216)
    counts = {"accepted": 0, "refused": 0}
    refused_fields = set()
    state = client.query().state_hash
    for k in range(10_000):
        request, command = random_request(rng, k + 1)
        client._socket.send_multipart([b"", request.SerializeToString()])
        held = request.query.wait_ms / 1000 if command == "query" and request.query.after_run else 0.0
        reply = client._receive(k + 1, client.timeout + held)
        assert reply.request_id == k + 1
        if reply.ok:
            counts["accepted"] += 1
            if command == "run":
                client.stop()
            state = client.query().state_hash
        else:
            counts["refused"] += 1
            assert reply.error.code and reply.error.field and reply.error.allowed, reply.error
            refused_fields.add(reply.error.field)
            now = client.query().state_hash
            assert now == state, f"refused {command} ({reply.error.message}) changed the state"
    # Both outcomes happened often, and refusals came from many different checks.
    assert counts["accepted"] > 500 and counts["refused"] > 2000, counts
    assert len(refused_fields) > 10, refused_fields
    print(f"random envelopes: {counts}, {len(refused_fields)} fields refused")
    # And the server still works normally (a Pause may have been accepted
    # last, and any accepted SetLoad left its loads: set them all again).
    client.resume()
    client.set_load(sigma_n=1e-3, tau=2e-4, p_inj=0.0)
    assert client.run(steps=100, timeout=60).reason == "steps"
