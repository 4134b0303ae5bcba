"""The tables and figures of a study from its archive (gouge.sweep.archive),
written by the code that writes them for a live study: the archive is
unpacked into OUT, and then

- an accuracy battery (each sweep is a member, named ``accuracy-<member>``)
  is tabulated as ``gouge accuracy --finished-only`` does: OUT/accuracy.csv,
  OUT/accuracy.json, OUT/accuracy.md (the Markdown tables) and
  OUT/figures/<member>.png;
- any other sweep gets what ``gouge sweep tables`` writes: cases.csv,
  summary.csv and figures/ in its folder.

Nothing is run."""
from __future__ import annotations

from pathlib import Path
from typing import Callable, List, Optional

from gouge.studies import accuracy
from gouge.sweep.archive import Archive, unpack
from gouge.sweep.tables import write_tables


def battery_members(read: Archive) -> Optional[List[str]]:
    """The accuracy members an archive holds, or None when it is not an
    accuracy battery."""
    known = {m.name for m in accuracy.BATTERY}
    sweeps = read.header["sweeps"]
    if all(folder in known and name == f"accuracy-{folder}" for folder, name in sweeps.items()):
        return list(sweeps)
    return None


def tables(archive: Path, out: Path, speeds: Optional[Path] = None, figures: bool = True,
           printer: Callable[[str], None] = print) -> dict:
    """Unpacks ``archive`` into ``out`` and writes its tables there; returns
    {"archive": the Archive read, "battery": the accuracy rows (None when it
    is not a battery), "sweeps": sweep folder -> write_tables' result (empty
    for a battery)}. ``speeds``: for a battery, the
    speed-ups of bench/knob_speeds.py, as the docs' tables give them."""
    out = Path(out)
    read = unpack(Path(archive), out)
    members = battery_members(read)
    if members is None:
        return {"archive": read, "battery": None,
                "sweeps": {name: write_tables(out / name, figures=figures) for name in read.header["sweeps"]}}
    rows = accuracy.run(out, members=members, finished_only=True, speeds=speeds, printer=printer,
                        draw_figures=figures)
    (out / "accuracy.md").write_text(accuracy.format_markdown(rows))
    return {"archive": read, "battery": rows, "sweeps": {}}
