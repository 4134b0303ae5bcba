"""Files of a sweep folder that other processes read while they change:
written to a temporary name in the same folder, flushed to disk, renamed."""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from gouge.records import to_jsonable


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Replaces ``path`` by ``data`` so that a reader sees the old file or the
    new one, never a part (and a crash leaves one of the two)."""
    path = Path(path)
    fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def write_text_atomic(path: Path, text: str) -> None:
    """``text`` (UTF-8) written like write_bytes_atomic."""
    write_bytes_atomic(path, text.encode("utf-8"))


def json_text(value: Any) -> str:
    """The text of a sweep folder's JSON files: indented, NaN and infinities
    as null."""
    return json.dumps(to_jsonable(value), indent=2) + "\n"


def write_json_atomic(path: Path, value: Any) -> None:
    """json_text(value), written atomically."""
    write_text_atomic(path, json_text(value))


def read_json(path: Path, default: Any = None) -> Any:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError):
        return default
