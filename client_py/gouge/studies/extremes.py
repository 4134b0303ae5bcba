"""The extremes battery: layers and load changes at the edges of what Gouge
accepts. Each case must end in finite values throughout — every query, every
published frame and every row of the run file's series — or be refused before
its first step with a message that names the rule it broke.

``python -m gouge extremes --out DIR [--full]`` runs it and writes
``DIR/extremes.json`` and ``DIR/extremes.md`` (docs/extremes.md is that
table); the test command runs the fast cases (tests/python/test_extremes.py).
"""
from __future__ import annotations

import json
import math
import re
import subprocess
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence

from gouge.analysis.run_file import finished_columns
from gouge.errors import GougeError, ServerError, ServerExited
from gouge.server import Server, find_server_binary

# A step is ("run", steps) or ("load", {set_load keyword arguments}); a load
# value given as a string "x2.5" multiplies the load in force.
Step = tuple


@dataclass(frozen=True)
class Case:
    name: str
    probes: str                      # the edge, in words
    scene: dict
    steps: Sequence[Step] = ()
    refused: str = ""                # when set: the refusal must contain this
    full_only: bool = False          # minutes of work: only with --full


def _dry(interior=300, **grains) -> dict:
    return {"grains": {"interior": interior, "aspect": 2.0, "seed": 3, **grains},
            "integration": {"c_dt": 0.2}, "load": {"sigma_n": 1e-3, "tau": 2e-4}}


def _wet(**fluid) -> dict:
    scene = _dry()
    scene["fluid"] = {"k_c": 1e-6, **fluid}
    return scene


def _with(scene: dict, section: str, **values) -> dict:
    out = json.loads(json.dumps(scene))
    out.setdefault(section, {}).update(values)
    return out


def stability_limit(scene: dict, binary: Optional[Path] = None) -> float:
    """The scene's c_dt stability limit, as the scene parser states it when a
    time step above it is refused (one definition: server/core/scene)."""
    probe = _with(scene, "integration", c_dt=1e6)
    out = subprocess.run([str(binary or find_server_binary().with_name("gouge-scene")), "-"],
                         input=json.dumps(probe), capture_output=True, text=True)
    match = re.search(r"c_dt < ([0-9.eE+-]+)", out.stderr + out.stdout)
    if not match:
        raise RuntimeError(f"gouge-scene did not state a stability limit: {out.stderr.strip()}")
    return float(match.group(1))


def cases(c_dt_limit: float) -> list[Case]:
    """The battery; c_dt_limit: stability_limit(_dry())."""
    sliding = [("run", 3000), ("load", {"tau": 5e-4}), ("run", 5000)]
    return [
        Case("fifty-grains", "the smallest layer: 50 interior grains, sheared",
             _dry(interior=50), [("run", 2000), ("load", {"tau": 6e-4}), ("run", 10000)]),
        Case("size-ratio-5", "d_max/d_min = 5 (0.4 to 2.0 d̄, d_std 0.5)",
             _dry(d_min=0.4, d_max=2.0, d_std=0.5), sliding),
        Case("aspect-0.4", "l/h = 0.4: a tall, narrow layer (the smallest aspect accepted)",
             _dry(aspect=0.4), sliding),
        Case("aspect-4", "l/h = 4: a wide, thin layer (the largest aspect accepted)",
             _dry(aspect=4.0), sliding),
        Case("tau-0.9", "tau = 0.9 sigma': far above friction, the layer runs away",
             _dry(), [("run", 1000), ("load", {"tau": 9e-4}), ("run", 10000)]),
        Case("sigma-n-x10", "sigma_n ×10 in one step mid-run, then ×0.1 back",
             _dry(), [("run", 2000), ("load", {"sigma_n": "x10"}), ("run", 4000),
                      ("load", {"sigma_n": "x0.1"}), ("run", 4000)]),
        Case("sigma-n-x0.1", "sigma_n ×0.1 in one step mid-run (tau kept below it)",
             _dry(), [("run", 2000), ("load", {"tau": 5e-5, "sigma_n": "x0.1"}), ("run", 6000)]),
        Case("dt-0.99-limit", f"c_dt = 0.99 of the stability limit ({0.99 * c_dt_limit:.4f}), 20,000 steps",
             _with(_dry(), "integration", c_dt=0.99 * c_dt_limit), [("run", 20000)]),
        Case("dt-0.99-limit-long", "the same for 100,000 steps, sheared",
             _with(_dry(), "integration", c_dt=0.99 * c_dt_limit),
             [("run", 20000), ("load", {"tau": 5e-4}), ("run", 80000)], full_only=True),
        Case("dt-above-limit", "c_dt at the stability limit is refused",
             _with(_dry(), "integration", c_dt=c_dt_limit * 1.0001), refused="stability limit"),
        Case("effective-stress-1e-3", "p_inj = 0.999 sigma_n: sigma' = 1e-3 sigma_n, tau at 0.2 sigma'",
             _wet(), [("run", 1000), ("load", {"tau": 2e-7, "p_inj": 0.999e-3, "ramp": 20}),
                      ("run", 6000)]),
        Case("p-inj-step-up-down", "P_inj +0.5 sigma_n in one step, then −0.5 back",
             _wet(), [("run", 1000), ("load", {"tau": 1e-4, "p_inj": 5e-4}), ("run", 4000),
                      ("load", {"p_inj": 0.0}), ("run", 4000)]),
        Case("p-inj-at-sigma-n", "P_inj ≥ sigma_n is refused unless asked for explicitly",
             _wet(), [("run", 100), ("load", {"p_inj": 1e-3})], refused="p_inj"),
        Case("k-c-1e-12", "k_c = 1e-12 d̄²: the fluid barely moves (implicit solver)",
             _wet(k_c=1e-12), [("run", 1000), ("load", {"p_inj": 2e-4}), ("run", 4000)]),
        Case("k-c-1e-2", "k_c = 1e-2 d̄²: ten decades above (implicit solver, far past the explicit limit)",
             _wet(k_c=1e-2), [("run", 1000), ("load", {"p_inj": 2e-4}), ("run", 4000)]),
        Case("explicit-past-limit", "the explicit fluid scheme above its stability limit is refused",
             _wet(k_c=1e-2, solver="explicit"), refused="fluid"),
        Case("hundred-thousand", "100,000 interior grains: preparation and 200 sheared steps",
             _dry(interior=100_000), [("run", 100), ("load", {"tau": 5e-4}), ("run", 100)],
             full_only=True),
    ]


def _non_finite(values: dict) -> list[str]:
    return sorted(k for k, v in values.items() if isinstance(v, float) and not math.isfinite(v))


def _state_values(state) -> dict:
    return {k: v for k, v in vars(state).items() if isinstance(v, float)}


@dataclass
class Outcome:
    name: str
    probes: str
    outcome: str                     # "finite", "refused", or "FAILED"
    # finite: every query, frame and run-file row finite, and each query a
    # possible layer (0 < porosity < 1, thickness > 0)
    detail: str = ""
    steps: int = 0
    frames: int = 0
    rows: int = 0
    wall_s: float = 0.0

    @property
    def passed(self) -> bool:
        return self.outcome != "FAILED"


def _load_arguments(client, wanted: dict) -> dict:
    loads = client.info().loads
    out = {}
    for key, value in wanted.items():
        if isinstance(value, str) and value.startswith("x"):
            value = float(value[1:]) * loads[key]
        out[key] = value
    return out


def run_case(case: Case, work: Path, cache=None, printer: Callable[[str], None] = lambda s: None) -> Outcome:
    """Runs one case in `work` and says how it ended."""
    start = time.monotonic()
    result = Outcome(case.name, case.probes, "FAILED")
    work.mkdir(parents=True, exist_ok=True)
    run_file = work / "run.h5"
    run_file.unlink(missing_ok=True)
    try:
        server = Server(scene=case.scene, run_file=run_file, cache=cache, startup_timeout=3600).start()
    except ServerExited as e:
        _refused_or_failed(case, result, _refusal_line(str(e)), "server did not start: ")
    else:
        frames: list = []      # the steps of the frames seen
        bad_frames: list = []  # what was non-finite in any of them
        try:
            _drive(case, server, result, frames, bad_frames)
        except ServerError as e:
            _refused_or_failed(case, result, str(e), "refused unexpectedly: ")
        except GougeError as e:
            result.detail = f"{type(e).__name__}: {e}"
        finally:
            server.stop()
        if result.outcome != "refused" and not result.detail:
            _check_records(run_file, frames, bad_frames, result)
    result.wall_s = time.monotonic() - start
    printer(f"{case.name}: {result.outcome} ({result.detail}) in {result.wall_s:.1f} s")
    return result


def _refused_or_failed(case: Case, result: Outcome, text: str, failure: str) -> None:
    if case.refused and case.refused in text:
        result.outcome, result.detail = "refused", text
    else:
        result.detail = failure + text


def _drive(case: Case, server: Server, result: Outcome, frames: list, bad_frames: list) -> None:
    """Plays the case's script with a listener on the frames; sets
    result.detail at the first wrong value of a query."""
    with server.client(timeout=600) as client:
        client.set_stream(every=100, record_every=100)
        stop = threading.Event()
        listener = threading.Thread(target=_listen, args=(client, frames, bad_frames, stop), daemon=True)
        listener.start()
        time.sleep(0.3)
        for kind, value in case.steps:
            if kind == "run":
                run = client.run(steps=value, timeout=3600)
                result.steps += run.end_step - run.start_step
                if run.reason != "steps":
                    result.detail = f"run ended by {run.reason!r} at step {run.end_step}"
                    break
            else:
                client.set_load(**_load_arguments(client, value))
            if wrong := _impossible(client.query()):
                result.detail = wrong
                break
        else:
            if case.refused:
                result.detail = f"expected a refusal naming {case.refused!r}; none came"
        stop.set()
        listener.join(timeout=5)
        client.shutdown()
    server.process.wait(timeout=60)


def _impossible(state) -> str:
    """What is wrong with a queried state ("" if nothing)."""
    if bad := _non_finite(_state_values(state)):
        return f"non-finite {', '.join(bad)} at step {state.step}"
    if not (0 < state.porosity < 1 and state.thickness > 0):
        return (f"an impossible layer at step {state.step}: porosity {state.porosity:.3g}, "
                f"thickness {state.thickness:.3g} d̄")
    return ""


def _check_records(run_file: Path, frames: list, bad_frames: list, result: Outcome) -> None:
    """The run file's series and the frames, all finite and not empty."""
    import h5py

    with h5py.File(run_file, "r") as f:
        series = finished_columns(f["series"])
        bad = sorted(name for name in series if not all(map(math.isfinite, series[name].astype(float))))
        result.rows = len(series["step"])
    result.frames = len(frames)
    if bad:
        result.detail = f"non-finite run-file series: {', '.join(bad)}"
    elif bad_frames:
        result.detail = f"non-finite frame values: {bad_frames[0]}"
    elif result.rows == 0 or result.frames == 0:
        result.detail = f"nothing recorded ({result.rows} rows, {result.frames} frames)"
    else:
        result.outcome = "finite"
        result.detail = f"{result.steps} steps, {result.rows} run-file rows, {result.frames} frames finite"


def _listen(client, frames: list, bad: list, stop: threading.Event) -> None:
    listener = type(client)(client.endpoint, timeout=1)
    try:
        while not stop.is_set():
            try:
                for frame in listener.stream(timeout=0.5):
                    frames.append(frame.state.step)
                    if wrong := _non_finite(_state_values(frame.state)):
                        bad.append(f"{', '.join(wrong)} at step {frame.state.step}")
                    if stop.is_set():
                        return
            except GougeError:
                continue  # no frame for half a second: look at `stop` again
    finally:
        listener.close()


def _refusal_line(text: str) -> str:
    for line in text.splitlines():
        if "scene key" in line or "error" in line.lower():
            return line.strip()
    return text.strip().splitlines()[-1] if text.strip() else ""


def run(out: Path, full: bool = False, only: Optional[Sequence[str]] = None, cache=None,
        printer: Callable[[str], None] = print) -> list[Outcome]:
    """Runs the battery (fast cases, or all with `full`) into `out`."""
    out = Path(out)
    battery = [c for c in cases(stability_limit(_dry())) if full or not c.full_only]
    if only:
        unknown = set(only) - {c.name for c in battery}
        if unknown:
            raise ValueError(f"unknown case(s) {', '.join(sorted(unknown))}; "
                             f"known: {', '.join(c.name for c in battery)}")
        battery = [c for c in battery if c.name in only]
    outcomes = [run_case(c, out / c.name, cache, printer) for c in battery]
    (out / "extremes.json").write_text(json.dumps([vars(o) for o in outcomes], indent=1))
    (out / "extremes.md").write_text(format_table(outcomes))
    return outcomes


def format_table(outcomes: Sequence[Outcome]) -> str:
    lines = ["| case | what it probes | outcome | detail | wall time [s] |", "|---|---|---|---|---|"]
    for o in outcomes:
        lines.append(f"| `{o.name}` | {o.probes} | **{o.outcome}** | {o.detail} | {o.wall_s:.1f} |")
    return "\n".join(lines) + "\n"
