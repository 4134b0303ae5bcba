"""Ensembles and parameter sweeps: one protocol over many scenes and seeds,
on Dask distributed, resumable, with error bars.

    from gouge import sweep
    report = sweep.run("experiments/dry-600-seeds.json", "build/sweeps/dry-600")
    print(report.summary_text())

or ``python -m gouge sweep SPEC --out DIR`` and ``python -m gouge sweep
status DIR``. The spec format is in gouge.sweep.spec; the folder layout in
docs/sweeps.md. Running the same sweep again skips finished cases and
resumes interrupted ones from their last checkpoint. With ``stop_when``
(gouge.sweep.stop_rule), each group runs its seeds in batches until its
targets are met, its comparison decided or its seed budget spent.
"""
from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Union

from gouge.sweep.adaptive import StoppingRun
from gouge.sweep.cases import Case, plan, status_of, write_case
from gouge.sweep.execute import Cluster, run_cases
from gouge.sweep.files import write_json_atomic
from gouge.sweep.spec import SpecError, SweepSpec, load_spec, parse_spec
from gouge.sweep.stop_tables import stop_lines
from gouge.sweep.stopping import Decision
from gouge.sweep.tables import write_tables

__all__ = ["run", "status", "prepare", "Cluster", "SpecError", "SweepSpec", "SweepReport",
           "load_spec", "parse_spec"]


@dataclasses.dataclass
class SweepReport:
    out: Path
    cases: List[Case]
    ran: List[str]            # ids of the cases run (or resumed) by this call
    skipped: List[str]        # ids already finished before this call
    failed: Dict[str, str]    # id -> error, over all cases of the sweep
    summary: List[dict]
    figures: List[Path]
    decision: Optional[Decision] = None   # the stop rule's, when the spec has one

    @property
    def ok(self) -> bool:
        return not self.failed

    def summary_text(self, quantities: Optional[List[str]] = None) -> str:
        lines = []
        for s in self.summary:
            if quantities and s["quantity"] not in quantities:
                continue
            where = ", ".join(f"{k}={v}" for k, v in s["axes"].items())
            lines.append(f"{(where + ': ') if where else ''}{s['quantity']} = {s['mean']:.5g} "
                         f"± {s['stderr']:.2g} (n = {s['n']}, std {s['std']:.2g})")
        return "\n".join(lines + (stop_lines(self.decision) if self.decision else []))


def _spec_of(spec: Union[str, os.PathLike, dict, SweepSpec]) -> SweepSpec:
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, dict):
        return parse_spec(spec)
    return load_spec(spec)


def prepare(spec: Union[str, os.PathLike, dict, SweepSpec], out: Union[str, os.PathLike]
            ) -> tuple[SweepSpec, List[Case]]:
    """Checks the spec, plans the cases and writes the sweep folder (sweep.json,
    a folder per case); a case whose scene the server refuses is marked
    failed with its message. Raises SpecError before writing anything."""
    spec = _spec_of(spec)
    cases = plan(spec)
    out = Path(out).resolve()  # servers run inside their case folders
    (out / "cases").mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "sweep.json", {"spec": spec.source, "name": spec.name,
                                           "axes": spec.axis_keys, "cases": [c.id for c in cases]})
    for case in cases:
        folder = write_case(case, out, spec)
        if case.refusal and status_of(folder).get("state") != "failed":
            write_json_atomic(folder / "status.json", {
                "state": "failed", "attempt": 0,
                "error": f"the server refuses the scene: {case.refusal}"})
    return spec, cases


def run(spec: Union[str, os.PathLike, dict, SweepSpec], out: Union[str, os.PathLike],
        cluster: Optional[Cluster] = None, progress: bool = True, figures: bool = True,
        binary: Optional[str] = None, cache: Optional[str] = None,
        printer: Callable[[str], None] = print) -> SweepReport:
    """Runs every unfinished case of ``spec`` (a file, a dict or a SweepSpec)
    into ``out`` and writes cases.csv, summary.csv and figures/. ``cluster``:
    where (default: an embedded cluster, one worker per core); ``binary``:
    the gouge-server to run (default: find_server_binary()); ``cache``: the
    packing cache the servers share (default: theirs)."""
    from gouge.server import find_server_binary

    spec, cases = prepare(spec, out)
    out = Path(out).resolve()
    binary = str(binary or find_server_binary())
    statuses = {c.id: status_of(c.folder(out)) for c in cases}
    states = {i: st.get("state") for i, st in statuses.items()}
    skipped = [c.id for c in cases if states[c.id] == "done"]
    refused = [c for c in cases if c.refusal]
    todo = [c for c in cases if states[c.id] != "done" and not c.refusal]
    more = None
    if spec.stop_rule is not None:
        # The rule picks what runs: the seeds each group needs for its next look.
        stopping = StoppingRun(spec.stop_rule, cases, out, [c.id for c in todo if states[c.id] == "failed"])
        within_budget, todo, more = len(todo), stopping.next_cases({}), stopping.next_cases
    # An interrupted case with a checkpoint goes on from there, not from the start.
    resumable = sum(1 for c in todo if statuses[c.id].get("checkpoint"))
    printer(f"sweep '{spec.name}': {len(cases)} cases in {out}; {len(skipped)} finished before, "
            f"{len(refused)} refused by the server, {len(todo)} to run"
            + (f" now (up to {within_budget} within the seed budget, as the stop rule asks)" if more else "")
            + (f", {resumable} of them resumed from a checkpoint" if resumable else ""))
    finished = run_cases(todo, out, cluster or Cluster(), spec.retries, binary, cache,
                         show_progress=progress, printer=printer, more=more) if todo else {}
    tables = write_tables(out, figures=figures)
    # A case the stop rule did not need stays pending: not a failure.
    failed = {r["case_id"]: r["error"] or r["state"] for r in tables["rows"]
              if r["state"] != "done" and not (more and r["state"] == "pending")}
    report = SweepReport(out, cases, [i for i, r in finished.items() if not r.get("skipped")],
                         skipped, failed, tables["summary"], tables["figures"], tables["decision"])
    write_json_atomic(out / "report.json", {"ran": report.ran, "skipped": report.skipped,
                                            "failed": report.failed})
    if report.decision is not None:
        for line in stop_lines(report.decision):
            printer(line)
    return report


def status(out: Union[str, os.PathLike]) -> List[Dict[str, Any]]:
    """One dict per case of the sweep in ``out``: id, axes, seed, state,
    attempt, wall time [s], the step reached, error."""
    out = Path(out)
    plan_file = out / "sweep.json"
    if not plan_file.exists():
        raise FileNotFoundError(f"{out} is not a sweep folder (no sweep.json)")
    rows = []
    for case_id in json.loads(plan_file.read_text())["cases"]:
        folder = out / "cases" / case_id
        case = json.loads((folder / "case.json").read_text())
        s = status_of(folder)
        rows.append({"id": case_id, "axes": case["axes"], "seed": case["seed"],
                     "state": s.get("state", "pending"), "attempt": s.get("attempt", 0),
                     "wall_time_s": s.get("wall_time_s"), "heartbeat": s.get("heartbeat"),
                     "checkpoint_step": (s.get("checkpoint") or {}).get("step"),
                     "error": s.get("error")})
    return rows
