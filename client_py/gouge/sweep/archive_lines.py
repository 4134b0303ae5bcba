"""The lines of a study archive on disk: JSON lines, gzip-compressed when the
name ends in ``.gz``. Written with a fixed gzip time stamp, so the same
cases give the same bytes and a repacked study that did not change shows
no change in git. Read line by line; anything unreadable is an
ArchiveError that names the file and the line."""
from __future__ import annotations

import gzip
import io
import json
import zlib
from pathlib import Path
from typing import Iterable, Iterator, Tuple

from gouge.sweep.files import write_bytes_atomic, write_text_atomic


class ArchiveError(ValueError):
    """A study archive that cannot be read, or a folder that cannot be
    packed or unpacked: the message names the file (and line) and what is
    wrong."""


def _is_compressed(path: Path) -> bool:
    return Path(path).name.endswith(".gz")


def write_lines(path: Path, records: Iterable[dict]) -> int:
    """Writes one compact JSON line per record (atomically: a reader sees the
    old archive or the new one); returns how many."""
    path = Path(path)
    text = "".join(json.dumps(r, separators=(",", ":"), allow_nan=False) + "\n" for r in records)
    if _is_compressed(path):
        buffer = io.BytesIO()
        # mtime=0 and no file name in the header: the bytes depend on the content only.
        with gzip.GzipFile(filename="", mode="wb", fileobj=buffer, compresslevel=9, mtime=0) as f:
            f.write(text.encode())
        write_bytes_atomic(path, buffer.getvalue())
    else:
        write_text_atomic(path, text)
    return text.count("\n")


def read_lines(path: Path) -> Iterator[Tuple[int, dict]]:
    """(line number from 1, record) for each line of the archive."""
    path = Path(path)
    if not path.is_file():
        raise ArchiveError(f"{path}: no such study archive")
    opener = gzip.open if _is_compressed(path) else open
    number = 0
    try:
        with opener(path, "rt", encoding="utf-8") as f:
            for number, line in enumerate(f, start=1):
                yield number, _record(path, number, line)
    except (EOFError, OSError, zlib.error, UnicodeDecodeError) as e:
        # gzip.BadGzipFile is an OSError; a cut-off stream is an EOFError.
        raise ArchiveError(f"{path}, line {number + 1}: the file breaks off or is corrupt there ({e}); "
                           "allowed: a complete study archive (pack it again from its sweep folder)") from None


def _record(path: Path, number: int, line: str) -> dict:
    if not line.endswith("\n"):
        raise ArchiveError(f"{path}, line {number}: the line is cut off (no end of line): "
                           "the file is truncated")
    try:
        record = json.loads(line)
    except json.JSONDecodeError as e:
        raise ArchiveError(f"{path}, line {number}: not a JSON line ({e.msg} at column {e.colno})") from None
    if not isinstance(record, dict):
        raise ArchiveError(f"{path}, line {number}: a line is a JSON object, not {type(record).__name__}")
    return record
