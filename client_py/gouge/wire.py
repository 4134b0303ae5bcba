"""The wire protocol: the bindings generated from proto/gouge.proto by the
build, and the protocol version this client speaks.

Nothing generated is committed. The build writes ``gouge_pb2.py`` into
``client_py/gouge/_proto`` (git-ignored) and into ``<build>/python``; this
module loads the first of: the package copy, ``$GOUGE_BUILD_DIR/python``,
``build/python`` next to the source tree.
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path

PROTOCOL_VERSION = 1


def _load():
    try:
        from gouge._proto import gouge_pb2  # type: ignore

        return gouge_pb2
    except ImportError:
        pass
    candidates = []
    if os.environ.get("GOUGE_BUILD_DIR"):
        candidates.append(Path(os.environ["GOUGE_BUILD_DIR"]) / "python")
    candidates.append(Path(__file__).resolve().parents[2] / "build" / "python")
    for directory in candidates:
        path = directory / "gouge_pb2.py"
        if path.is_file():
            spec = importlib.util.spec_from_file_location("gouge_pb2", path)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            return module
    raise ImportError(
        "gouge protocol bindings not found: build the project first "
        "(cmake --build build), or set GOUGE_BUILD_DIR to the build directory"
    )


pb = _load()
