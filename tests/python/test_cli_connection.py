"""How the verbs reach a server: --timeout 0 (no limit) in every verb, an
endpoint written without its transport, and what `stream` says and returns
when the diagnostics go quiet."""
import json
import os
import subprocess
import sys
import time

from test_cli_mistakes import ROOT, gouge_cli, one_line_error


def test_timeout_zero_means_no_limit_in_run_query_and_info(server):
    e = ("--endpoint", server.endpoint, "--timeout", "0")
    for verb, key in ((("info",), "scene_name"), (("query",), "step"),
                      (("run", "--steps", "50"), "end_step")):
        out = gouge_cli(*verb, *e)
        assert out.returncode == 0, f"{verb}: {out.stderr}"
        assert key in json.loads(out.stdout)
    assert json.loads(gouge_cli("query", *e).stdout)["step"] == 50


def test_stream_with_timeout_zero_waits_for_the_run(client, server):
    client.start_run(steps=10 ** 7)
    try:
        out = gouge_cli("stream", "--count", "2", "--endpoint", server.endpoint, "--timeout", "0")
    finally:
        client.stop()
    assert out.returncode == 0, out.stderr
    assert [json.loads(line)["state"]["step"] > 0 for line in out.stdout.splitlines()] == [True, True]


def test_a_negative_timeout_is_refused_naming_it(server):
    line = one_line_error(gouge_cli("info", "--endpoint", server.endpoint, "--timeout", "-1"))
    assert "--timeout = '-1'" in line and "≥ 0" in line


def test_an_endpoint_without_tcp_is_one_clear_line(server):
    address = server.endpoint.replace("tcp://", "")
    for verb in ("info", "query"):
        line = one_line_error(gouge_cli(verb, "--endpoint", address))
        assert f"endpoint = '{address}'" in line and f"did you mean tcp://{address}" in line


def test_stream_exits_0_after_a_quiet_spell_that_followed_messages(client, server):
    client.set_stream(every=20)
    viewer = stream_in_background(server, "--timeout", "3")
    client.run(steps=400)  # frames, then silence: the viewer's timeout ends it
    out, err = viewer.communicate(timeout=60)
    assert len(out.splitlines()) >= 5, err
    assert viewer.returncode == 0, err


def test_stream_during_a_run_does_not_say_frames_need_a_run(client, server):
    client.set_stream(every=10 ** 9)  # a run goes on, but no frame comes within the timeout
    client.start_run(steps=10 ** 8)
    try:
        line = one_line_error(gouge_cli("stream", "--endpoint", server.endpoint, "--timeout", "1"))
    finally:
        client.stop()
    assert "a run is running" in line and "every 1000000000 steps" in line
    assert "only while" not in line


def stream_in_background(server, *options):
    """`gouge stream` started before what it should see; returns once its
    subscription has had time to take."""
    viewer = subprocess.Popen([sys.executable, "-m", "gouge", "stream", "--endpoint", server.endpoint,
                               *options], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env=dict(os.environ, PYTHONPATH=str(ROOT / "client_py")))
    time.sleep(1.5)
    return viewer


def test_events_only_stream_prints_events_and_no_frames(client, server):
    client.set_stream(every=5)
    viewer = stream_in_background(server, "--events-only", "--count", "2", "--timeout", "20")
    client.run(steps=200)
    client.run(steps=200)
    out, err = viewer.communicate(timeout=60)
    assert viewer.returncode == 0, err
    lines = [json.loads(line) for line in out.splitlines()]
    assert len(lines) == 2 and all("kind" in m and "state" not in m for m in lines)
    assert {m["kind"] for m in lines} <= {"run_started", "run_finished"}
