"""The sweep spec: a JSON document read as strictly as a scene.

    {
      "name": "dry-600-seeds",                 # optional: a label for the output
      "scene": "default",                      # built-in name, scene file, or an inline object
      "axes": {                                # optional
        "grid": {"load.tau": [3e-4, 3.5e-4]},  #   every combination of these
        "zip": {"fluid.k_c": [1e-6, 1e-7],     #   these side by side (equal lengths)
                "fluid.n_f": [1, 2]}
      },
      "seeds": 8,                              # a count (seeds 1..8) or a list of seeds
      "protocol": {"name": "loop", "settings": {"setup": "A", "hold": 1500}},
      "limits": {"wall_time_s": 3600, "memory_mb": 4000},
      "checkpoint_every_s": 60,                # wall time between periodic checkpoints
      "retries": 2,                            # extra attempts after a worker is lost
      "stop_when": {"targets": {"mu_static": {"se": 0.005}}}   # optional: gouge.sweep.stop_rule
    }

Every mistake is refused with the key, the value and what is allowed, before
anything runs (SpecError). Axis keys are dotted scene keys, or
``protocol.settings.NAME`` for a protocol setting; the scene values an axis
takes are checked case by case by the server's own scene reader
(gouge.sweep.cases), so a value out of range fails that case only.
"""
from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

from gouge.sweep import protocol_spec
from gouge.sweep.stop_rule import StopRule, parse_stop_rule


class SpecError(ValueError):
    """A sweep spec refused: ``key`` (dotted path), ``value`` and ``allowed``."""

    def __init__(self, key: str, value: Any, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"sweep spec key '{key}' = {_describe(value)}: {allowed}")


def _describe(value: Any) -> str:
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


@dataclasses.dataclass(frozen=True)
class Limits:
    """Per-case limits: wall time [s] of one attempt and server memory (RSS) [MB];
    None = no limit."""
    wall_time_s: Optional[float] = None
    memory_mb: Optional[float] = None


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    name: str
    scene: Union[str, dict]           # built-in name, absolute path of a file, or inline
    scene_is_file: bool
    grid: Dict[str, list]
    zipped: Dict[str, list]
    seeds: Optional[List[int]]        # None: the base scene's own seed
    protocol: protocol_spec.ProtocolSpec
    limits: Limits
    checkpoint_every_s: float
    retries: int
    source: dict                      # the spec as read (for the record)
    stop_rule: Optional[StopRule] = None  # None: every seed runs

    @property
    def axis_keys(self) -> List[str]:
        return list(self.grid) + list(self.zipped)


_TOP_KEYS = {"name": "a label (text)",
             "scene": "a built-in scene name, a scene file or an inline scene object",
             "axes": "an object with 'grid' and/or 'zip'",
             "seeds": "a positive count or a non-empty list of distinct positive integers",
             "protocol": "an object with 'name' and 'settings'",
             "limits": "an object with 'wall_time_s' and/or 'memory_mb'",
             "checkpoint_every_s": "a wall time in seconds, > 0",
             "retries": "an integer from 0 to 10",
             "stop_when": "an object with 'targets' and/or 'compare' (and 'batch', 'min_seeds')"}


def _check_keys(obj: dict, allowed: Dict[str, str], where: str) -> None:
    for key in obj:
        if key not in allowed:
            path = f"{where}.{key}" if where else key
            raise SpecError(path, obj[key], "unknown key; allowed here: " + ", ".join(allowed))


def _number(value: Any, key: str, lo: float, hi: float = math.inf, open_lo: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(key, value, f"a finite number {'>' if open_lo else '≥'} {lo:g}")
    if value < lo or (open_lo and value == lo) or value > hi:
        bound = f"{'>' if open_lo else '≥'} {lo:g}" + (f" and ≤ {hi:g}" if math.isfinite(hi) else "")
        raise SpecError(key, value, f"a number {bound}")
    return float(value)


def _axis(values: Any, key: str, distinct: bool = True) -> list:
    """One axis' values; ``distinct``: no value twice (a grid axis; a zip
    axis may repeat a value as long as the zipped cases differ)."""
    if not isinstance(values, list) or not values:
        raise SpecError(key, values, "a non-empty list of values")
    seen = set()
    for v in values:
        if isinstance(v, (dict, list)) or v is None:
            raise SpecError(key, values, "a list of numbers, strings or booleans")
        if isinstance(v, float) and not math.isfinite(v):
            raise SpecError(key, values, "finite values (no NaN or infinity)")
        marker = json.dumps(v)
        if distinct and marker in seen:
            raise SpecError(key, values, f"distinct values ({marker} is repeated)")
        seen.add(marker)
    return list(values)


def _axis_key(key: Any, where: str) -> str:
    parts = key.split(".") if isinstance(key, str) else []
    if len(parts) < 2 or not all(p.isidentifier() for p in parts):
        raise SpecError(where, key, "a dotted scene key such as 'load.tau' or 'fluid.k_c', "
                                    "or 'protocol.settings.NAME'")
    if parts[0] == "protocol" and (len(parts) != 3 or parts[1] != "settings"):
        raise SpecError(where, key, "a protocol axis is 'protocol.settings.NAME'")
    if key in ("grains.seed", "name"):
        raise SpecError(where, key, "not an axis: give seeds with the top-level 'seeds'")
    return key


def _axes(axes: Any) -> Tuple[Dict[str, list], Dict[str, list]]:
    if axes is None:
        return {}, {}
    if not isinstance(axes, dict):
        raise SpecError("axes", axes, _TOP_KEYS["axes"])
    _check_keys(axes, {"grid": "", "zip": ""}, "axes")
    grid, zipped = {}, {}
    for part, target in (("grid", grid), ("zip", zipped)):
        block = axes.get(part, {})
        if not isinstance(block, dict) or (part in axes and not block):
            raise SpecError(f"axes.{part}", block, "a non-empty object of dotted scene key: list of values")
        for key, values in block.items():
            k = _axis_key(key, f"axes.{part}")
            if k in grid or k in zipped:
                raise SpecError(f"axes.{part}.{k}", values, "each key on one axis only")
            target[k] = _axis(values, f"axes.{part}.{k}", distinct=part == "grid")
    lengths = {k: len(v) for k, v in zipped.items()}
    if len(set(lengths.values())) > 1:
        raise SpecError("axes.zip", lengths, "lists of equal length (they are taken side by side)")
    seen: Dict[str, int] = {}
    for i, case in enumerate(zip(*zipped.values())):
        marker = json.dumps(case)
        if marker in seen:
            raise SpecError("axes.zip", zipped, f"distinct cases side by side (case {i} repeats case "
                                                f"{seen[marker]}: {dict(zip(zipped, case))})")
        seen[marker] = i
    return grid, zipped


def axis_combinations(grid: Dict[str, list], zipped: Dict[str, list]) -> List[Dict[str, Any]]:
    """Every combination of axis values: the grid's product times the zipped rows."""
    products = [dict(zip(grid, values)) for values in itertools.product(*grid.values())]
    rows = [dict(zip(zipped, values)) for values in zip(*zipped.values())] if zipped else [{}]
    return [{**g, **z} for g in products for z in rows]


def _stop_rule(document: dict, seeds: Optional[List[int]], grid: Dict[str, list],
               zipped: Dict[str, list]) -> Optional[StopRule]:
    if "stop_when" not in document:
        return None
    return parse_stop_rule(document["stop_when"], seeds, grid, zipped, axis_combinations(grid, zipped),
                           SpecError)


def parse_stop_when(document: dict) -> Optional[StopRule]:
    """The StopRule of a spec document (None without stop_when), checked
    against its seeds and axes alone: what a sweep folder's tables need."""
    return _stop_rule(document, _seeds(document.get("seeds")), *_axes(document.get("axes")))


def _seeds(seeds: Any) -> Optional[List[int]]:
    if seeds is None:
        return None
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if not 1 <= seeds <= 100000:
            raise SpecError("seeds", seeds, "a count from 1 to 100000 (seeds 1..count)")
        return list(range(1, seeds + 1))
    if (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool)
                                                  and 1 <= s < 2**31 for s in seeds)
            and len(set(seeds)) == len(seeds)):
        return list(seeds)
    raise SpecError("seeds", seeds, _TOP_KEYS["seeds"])


def _scene(scene: Any, base_dir: Path) -> Tuple[Union[str, dict], bool]:
    if isinstance(scene, dict):
        return scene, False
    if not isinstance(scene, str) or not scene:
        raise SpecError("scene", scene, _TOP_KEYS["scene"])
    if scene.endswith(".json") or os.sep in scene:
        path = (base_dir / scene).resolve()
        if not path.is_file():
            raise SpecError("scene", scene, f"a readable scene file (looked for {path})")
        return str(path), True
    return scene, False  # a built-in name; the server's reader checks it


def _limits(limits: Any) -> Limits:
    if limits is None:
        return Limits()
    if not isinstance(limits, dict):
        raise SpecError("limits", limits, _TOP_KEYS["limits"])
    _check_keys(limits, {"wall_time_s": "", "memory_mb": ""}, "limits")
    out = {}
    for key in ("wall_time_s", "memory_mb"):
        if key in limits:
            out[key] = _number(limits[key], f"limits.{key}", 0.0)
    return Limits(**out)


def parse_spec(document: Any, base_dir: Union[str, os.PathLike] = ".") -> SweepSpec:
    """A SweepSpec from a parsed JSON object (relative scene files are taken
    from ``base_dir``). Raises SpecError."""
    if not isinstance(document, dict):
        raise SpecError("(spec)", document, "a JSON object")
    _check_keys(document, _TOP_KEYS, "")
    for required in ("scene", "protocol"):
        if required not in document:
            raise SpecError(required, None, "required: " + _TOP_KEYS[required])
    name = document.get("name", "sweep")
    if not isinstance(name, str) or not name:
        raise SpecError("name", name, _TOP_KEYS["name"])
    scene, is_file = _scene(document["scene"], Path(base_dir))
    grid, zipped = _axes(document.get("axes"))
    seeds = _seeds(document.get("seeds"))
    retries = document.get("retries", 2)
    if isinstance(retries, bool) or not isinstance(retries, int) or not 0 <= retries <= 10:
        raise SpecError("retries", retries, _TOP_KEYS["retries"])
    return SweepSpec(
        name=name, scene=scene, scene_is_file=is_file, grid=grid, zipped=zipped,
        seeds=seeds,
        protocol=protocol_spec.parse_protocol(document["protocol"], SpecError),
        limits=_limits(document.get("limits")),
        checkpoint_every_s=_number(document.get("checkpoint_every_s", 60.0), "checkpoint_every_s", 0.0),
        retries=retries, source=document,
        stop_rule=_stop_rule(document, seeds, grid, zipped))


def load_spec(path: Union[str, os.PathLike], stop_when: Any = None) -> SweepSpec:
    """Reads and checks a spec file (relative scene paths are taken from its
    folder); ``stop_when``, when given, replaces the file's (the command
    line's --stop-when)."""
    path = Path(path)
    try:
        document = json.loads(path.read_text())
    except OSError as e:
        raise SpecError("(file)", str(path), f"a readable spec file ({e.strerror})") from None
    except json.JSONDecodeError as e:
        raise SpecError("(file)", str(path), f"valid JSON (line {e.lineno}, column {e.colno}: {e.msg})") from None
    if stop_when is not None and isinstance(document, dict):
        document = dict(document, stop_when=stop_when)
    return parse_spec(document, path.parent)
