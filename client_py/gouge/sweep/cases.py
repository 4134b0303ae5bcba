"""From a spec to cases: the scene of each combination of axis values and
seed, resolved by the server's own scene reader (``gouge-scene``), and a
stable id — a hash of everything that determines the case's result.

A case folder ``DIR/cases/<id>/`` holds ``case.json`` (what the case is),
``scene.json`` (the scene as the server will read it), and once it runs
``status.json``, ``server.log``, the run files and ``results.json``.
"""
from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import subprocess
from functools import lru_cache
from pathlib import Path
from typing import Any, Dict, List, Optional

from gouge.protocols.registry import check_settings
from gouge.server import find_server_binary
from gouge.sweep.files import read_json, write_json_atomic
from gouge.sweep.spec import SpecError, SweepSpec, axis_combinations


@dataclasses.dataclass
class Case:
    id: str
    axes: Dict[str, Any]          # dotted key -> value of this case
    seed: Optional[int]
    scene: dict                   # the scene document handed to the server
    resolved: Optional[dict]      # the server's resolved form (None: refused)
    refusal: Optional[str]        # the server's message when it refuses the scene
    protocol: dict                # name, settings (with this case's protocol axes), function

    def folder(self, out: Path) -> Path:
        return Path(out) / "cases" / self.id


def scene_tool() -> Path:
    """gouge-scene, beside the gouge-server that cases will run."""
    tool = find_server_binary().parent / "gouge-scene"
    if not tool.exists():
        raise FileNotFoundError(f"{tool} not found: build the project (cmake --build build)")
    return tool


def _scene_tool_run(args: List[str], stdin: Optional[str] = None) -> subprocess.CompletedProcess:
    return subprocess.run([str(scene_tool()), *args], input=stdin, capture_output=True, text=True,
                          timeout=60)


def resolve_scene(document: dict) -> tuple[Optional[dict], Optional[str], str]:
    """(resolved scene, None, "") or (None, the server's refusal, the key it names)."""
    r = _scene_tool_run(["-"], json.dumps(document))
    if r.returncode == 0:
        return json.loads(r.stdout), None, ""
    try:
        refusal = json.loads(r.stdout.strip().splitlines()[-1])
        return None, refusal["error"], refusal.get("key", "")
    except (ValueError, IndexError, KeyError):
        return None, (r.stderr or r.stdout).strip(), ""


def base_document(spec: SweepSpec) -> dict:
    """The base scene as written: inline, from its file, or a built-in's text."""
    if isinstance(spec.scene, dict):
        return copy.deepcopy(spec.scene)
    if spec.scene_is_file:
        try:
            return json.loads(Path(spec.scene).read_text())
        except json.JSONDecodeError as e:
            raise SpecError("scene", spec.scene, f"a JSON scene file ({e})") from None
    r = _scene_tool_run(["--source", spec.scene])
    if r.returncode != 0:
        raise SpecError("scene", spec.scene, (r.stderr or r.stdout).strip().removeprefix("gouge-scene: "))
    return json.loads(r.stdout)


def set_dotted(document: dict, key: str, value: Any) -> None:
    """document["a"]["b"] = value for key "a.b" (missing sections are made)."""
    *parents, last = key.split(".")
    node = document
    for p in parents:
        child = node.setdefault(p, {})
        if not isinstance(child, dict):
            raise SpecError(key, value, f"a key inside a section, but '{p}' is {json.dumps(child)}")
        node = child
    node[last] = value


#: Axis keys under this prefix set protocol settings, not scene keys.
PROTOCOL_AXIS = "protocol.settings."


def protocol_of_case(spec: SweepSpec, axes: Dict[str, Any]) -> dict:
    """The spec's protocol with this combination's protocol axes set, checked
    like the spec's own settings."""
    protocol = spec.protocol.to_json()
    settings = dict(protocol["settings"])
    for key, value in axes.items():
        if key.startswith(PROTOCOL_AXIS):
            settings[key[len(PROTOCOL_AXIS):]] = value
    if spec.protocol.name != "function":
        check_settings(spec.protocol.name, settings, SpecError)
    return dict(protocol, settings=settings)


def combinations(spec: SweepSpec) -> List[Dict[str, Any]]:
    """Every combination of axis values: the grid's product times the zipped rows."""
    return axis_combinations(spec.grid, spec.zipped)


@lru_cache(maxsize=None)
def server_identity(binary: str) -> Dict[str, str]:
    """The server's version and a hash of its executable: a rebuilt server
    whose bits differ gives new case ids (its results may differ)."""
    tool = Path(binary).parent / "gouge-scene"
    version = subprocess.run([str(tool), "--version"], capture_output=True, text=True).stdout.strip()
    digest = hashlib.sha256(Path(binary).read_bytes()).hexdigest()[:16]
    return {"version": version, "build": digest}


def case_id(scene: Any, protocol: dict, identity: Dict[str, str]) -> str:
    text = json.dumps({"scene": scene, "protocol": protocol, "server": identity}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def plan(spec: SweepSpec) -> List[Case]:
    """The cases of ``spec``. A scene the server refuses makes a case that
    fails without running, unless the refusal is of an axis key itself (a
    key the scene does not have): that is a mistake in the spec."""
    base = base_document(spec)
    identity = server_identity(str(find_server_binary()))
    cases = []
    for axes in combinations(spec):
        protocol = protocol_of_case(spec, axes)
        for seed in (spec.seeds or [None]):
            document = copy.deepcopy(base)
            for key, value in axes.items():
                if not key.startswith(PROTOCOL_AXIS):
                    set_dotted(document, key, value)
            if seed is not None:
                set_dotted(document, "grains.seed", seed)
            resolved, refusal, key = resolve_scene(document)
            if refusal and key in axes and "unknown key" in refusal:
                raise SpecError(f"axes: {key}", axes[key], f"a key of the scene ({refusal})")
            cid = case_id(resolved if resolved is not None else document, protocol, identity)
            cases.append(Case(cid, axes, seed, document, resolved, refusal, protocol))
    ids = [c.id for c in cases]
    if len(set(ids)) != len(ids):
        raise SpecError("axes", spec.source.get("axes"),
                        "axes that change the scene: two combinations give the same scene")
    return cases


def write_case(case: Case, out: Path, spec: SweepSpec) -> Path:
    """The case folder with case.json and scene.json (kept when they exist:
    the id already says they are the same)."""
    folder = case.folder(out)
    folder.mkdir(parents=True, exist_ok=True)
    if not (folder / "case.json").exists():
        write_json_atomic(folder / "scene.json", case.scene)
        write_json_atomic(folder / "case.json", {
            "id": case.id, "sweep": spec.name, "axes": case.axes, "seed": case.seed,
            "protocol": case.protocol, "resolved_scene": case.resolved,
            "limits": dataclasses.asdict(spec.limits), "checkpoint_every_s": spec.checkpoint_every_s,
            "server": server_identity(str(find_server_binary()))})
    return folder


def status_of(folder: Path) -> dict:
    """status.json of a case folder ({"state": "pending"} before it ran)."""
    return read_json(folder / "status.json", {"state": "pending"})
