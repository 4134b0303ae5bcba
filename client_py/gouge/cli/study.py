"""``python -m gouge study pack FOLDER ARCHIVE``, ``study unpack ARCHIVE
FOLDER`` and ``study tables ARCHIVE --out DIR``: a study's sweep folders as
one committed file (gouge.sweep.archive), back as folders a sweep resumes
from, and its tables and figures rebuilt from it (gouge.studies.archived)."""
from __future__ import annotations

import sys
from pathlib import Path

from gouge.cli.registry import arg, command

_PATHS = {"pack": ("FOLDER", "ARCHIVE"), "unpack": ("ARCHIVE", "FOLDER"), "tables": ("ARCHIVE",)}


def _summary(header: dict) -> str:
    return f"{header['cases']} cases of {len(header['sweeps'])} sweep(s): {', '.join(header['sweeps'].values())}"


@command("study", "a study's sweep folders as one archive file: 'pack FOLDER ARCHIVE', "
                  "'unpack ARCHIVE FOLDER' (a sweep resumes from it), 'tables ARCHIVE --out DIR'",
         [arg("action", choices=sorted(_PATHS), help="pack, unpack or tables"),
          arg("paths", nargs="+", help="pack: FOLDER ARCHIVE; unpack: ARCHIVE FOLDER; tables: ARCHIVE"),
          arg("--out", help="with 'tables': the folder the archive is unpacked into and its tables written to"),
          arg("--speeds", help="with 'tables' of an accuracy battery: bench/knob_speeds.py's speed-ups, "
                               "as the docs' tables give them"),
          arg("--no-figures", action="store_true", help="with 'tables': the tables only")], server=False)
def cmd_study(args) -> int:
    from gouge.sweep.archive import pack, unpack
    from gouge.sweep.archive_lines import ArchiveError

    wanted = _PATHS[args.action]
    if len(args.paths) != len(wanted):
        print(f"gouge study {args.action}: give {' '.join(wanted)} (got {len(args.paths)} path(s))",
              file=sys.stderr)
        return 2
    if args.action == "tables" and not args.out:
        print("gouge study tables: give the folder for the tables with --out DIR", file=sys.stderr)
        return 2
    if args.action != "tables" and args.out:
        print(f"gouge study {args.action}: --out goes with 'tables' only (the folder is a path here)",
              file=sys.stderr)
        return 2
    try:
        if args.action == "pack":
            print(f"wrote {args.paths[1]}: {_summary(pack(Path(args.paths[0]), Path(args.paths[1])))}")
        elif args.action == "unpack":
            read = unpack(Path(args.paths[0]), Path(args.paths[1]))
            print(f"unpacked {_summary(read.header)} into {args.paths[1]}")
        else:
            return _tables(args)
    except (ArchiveError, OSError) as e:
        print(f"gouge study {args.action}: {e}", file=sys.stderr)
        return 2
    return 0


def _tables(args) -> int:
    from gouge.studies import accuracy, archived

    written = archived.tables(Path(args.paths[0]), Path(args.out), speeds=args.speeds,
                              figures=not args.no_figures)
    if written["battery"] is not None:
        print(accuracy.format_table(written["battery"]))
        print(f"wrote {Path(args.out) / 'accuracy.csv'}, accuracy.json, accuracy.md"
              + ("" if args.no_figures else " and figures/"))
    for name, tables in written["sweeps"].items():
        print(f"wrote {Path(args.out) / name / 'cases.csv'} ({len(tables['rows'])} cases), summary.csv "
              f"and {len(tables['figures'])} figures")
    return 0
