"""``python -m gouge sweep SPEC --out DIR``, and ``sweep status|tables|compare``
on finished sweep folders."""
from __future__ import annotations

import sys
from pathlib import Path

from gouge.cli.registry import arg, command

_ARGUMENTS = [
    arg("spec", help="sweep spec (JSON); or 'status' to report on DIR, 'tables' to write "
                      "its cases.csv, summary.csv and figures again, 'compare' for DIR_A DIR_B"),
    arg("dir", nargs="*", help="with 'status' or 'tables': the sweep folder; with 'compare': two"),
    arg("--quantity", action="append", help="with 'compare': a scalar to compare (repeatable; default all)"),
    arg("--figure", help="with 'compare': also draw the comparison into this PNG"),
    arg("--labels", nargs=2, metavar=("A", "B"), help="with 'compare': names of the two ensembles"),
    arg("--out", help="sweep folder (cases/, cases.csv, summary.csv, figures/)"),
    arg("--scheduler", help="address of a running Dask scheduler (tcp://host:8786, tls://...)"),
    arg("--scheduler-file", help="scheduler file written by dask-scheduler --scheduler-file"),
    arg("--workers", type=int, help="workers of the embedded cluster (default: one per core)"),
    arg("--tls-ca-file", help="CA certificate of the cluster (TLS)"),
    arg("--tls-cert", help="this client's certificate (TLS)"),
    arg("--tls-key", help="this client's private key (TLS)"),
    arg("--cache", help="packing cache shared by the cases' servers"),
    arg("--stop-when", metavar="RULE",
         help="stop each group's seeds once decided (replaces the spec's stop_when): "
              "'mu_static:se=0.005,delta_mu:relative_se=0.1,batch=4,min_seeds=4', or stop_when's JSON object"),
    arg("--no-progress", action="store_true", help="no progress bar"),
    arg("--no-figures", action="store_true", help="tables only"),
    arg("--rescore", action="store_true",
         help="with 'tables': compute the scalars again from each results.json (newer analysis)"),
]


def _security(args):
    given = [args.tls_ca_file, args.tls_cert, args.tls_key]
    if not any(given):
        return None
    if not all(given):
        raise SystemExit("gouge sweep: TLS needs --tls-ca-file, --tls-cert and --tls-key together")
    from distributed.security import Security

    return Security(tls_ca_file=args.tls_ca_file, tls_client_cert=args.tls_cert,
                    tls_client_key=args.tls_key, require_encryption=True)


def _is_sweep_folder(folder: str) -> bool:
    """True, or False after saying on stderr that it is not one."""
    if (Path(folder) / "sweep.json").exists():
        return True
    print(f"gouge sweep: {folder} is not a sweep folder (no sweep.json)", file=sys.stderr)
    return False


def print_status(out: str) -> int:
    from gouge import sweep

    if not _is_sweep_folder(out):
        return 2
    rows = sweep.status(out)
    counts = {}
    for r in rows:
        counts[r["state"]] = counts.get(r["state"], 0) + 1
    print(f"{out}: {len(rows)} cases: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
    for r in rows:
        axes = " ".join(f"{k}={v}" for k, v in r["axes"].items())
        where = f"step {r['checkpoint_step']}" if r["checkpoint_step"] is not None else ""
        wall = f"{r['wall_time_s']:.1f} s" if r["wall_time_s"] is not None else ""
        print(f"  {r['id']}  {axes} seed={r['seed']}  {r['state']:<8} attempt {r['attempt']}  "
              f"{wall}  {where}  {r['error'] or ''}".rstrip())
    return 0 if counts.get("failed", 0) == 0 else 1


def write_tables_again(out: str, figures: bool, rescore: bool = False) -> int:
    from gouge.sweep import tables as sweep_tables
    from gouge.sweep.spec import SpecError
    from gouge.sweep.tables import write_tables

    if not _is_sweep_folder(out):
        return 2
    if rescore:
        print(f"scalars computed again for {sweep_tables.rescore(Path(out))} cases")
    try:
        tables = write_tables(Path(out), figures=figures)
    except SpecError as e:  # a stop rule naming a scalar the cases do not report
        print(f"gouge sweep tables: {e}", file=sys.stderr)
        return 2
    print(f"wrote {Path(out) / 'cases.csv'} ({len(tables['rows'])} cases), {Path(out) / 'summary.csv'} "
          f"and {len(tables['figures'])} figures")
    return 0


def print_comparison(a: str, b: str, quantities, figure=None, labels=None) -> int:
    from gouge.sweep.compare import compare, format_comparison

    if not (_is_sweep_folder(a) and _is_sweep_folder(b)):
        return 2
    try:
        rows = compare(Path(a), Path(b), quantities)
    except KeyError as e:
        print(f"gouge sweep compare: {e.args[0]}", file=sys.stderr)
        return 2
    print(format_comparison(rows, a, b))
    if figure:
        from gouge.figures.sweep import comparison_figure  # the [analysis] extra: matplotlib

        a_label, b_label = labels or (Path(a).name, Path(b).name)
        print(f"wrote {comparison_figure(rows, a_label, b_label, Path(figure))}")
    return 0


@command("sweep", "run a sweep spec over seeds and parameters on Dask (resumable); "
                  "'sweep status DIR' reports on one", _ARGUMENTS, server=False)
def cmd_sweep(args) -> int:
    from gouge import sweep
    from gouge.sweep.stop_rule import stop_when_from_text

    verbs = {"status": 1, "tables": 1, "compare": 2}
    if args.spec in verbs and len(args.dir) != verbs[args.spec]:
        raise SystemExit(f"gouge sweep {args.spec}: give {verbs[args.spec]} sweep folder(s)")
    if args.spec == "status":
        return print_status(args.dir[0])
    if args.spec == "tables":
        return write_tables_again(args.dir[0], figures=not args.no_figures, rescore=args.rescore)
    if args.spec == "compare":
        return print_comparison(*args.dir, quantities=args.quantity, figure=args.figure, labels=args.labels)
    if args.dir:
        raise SystemExit(f"gouge sweep: unexpected argument '{args.dir[0]}' (the folder goes in --out)")
    if args.scheduler and args.scheduler_file:
        raise SystemExit("gouge sweep: give --scheduler or --scheduler-file, not both")
    if not args.out:
        raise SystemExit("gouge sweep: give the sweep folder with --out DIR")
    try:
        cluster = sweep.Cluster(scheduler=args.scheduler, scheduler_file=args.scheduler_file,
                                workers=args.workers, security=_security(args))
        spec = args.spec
        if args.stop_when:
            spec = sweep.load_spec(args.spec, stop_when=stop_when_from_text(args.stop_when))
        report = sweep.run(spec, args.out, cluster=cluster, progress=not args.no_progress,
                           figures=not args.no_figures, cache=args.cache)
    except (sweep.SpecError, ValueError) as e:
        print(f"gouge sweep: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gouge sweep: interrupted; the same command resumes where the cases stopped",
              file=sys.stderr)
        return 130
    print(f"ran {len(report.ran)}, skipped {len(report.skipped)} finished; "
          f"wrote {Path(args.out) / 'cases.csv'}, {Path(args.out) / 'summary.csv'} "
          f"and {len(report.figures)} figures")
    if report.failed:
        print(f"{len(report.failed)} cases failed:", file=sys.stderr)
        for case_id, error in report.failed.items():
            print(f"  {case_id}: {error}", file=sys.stderr)
        return 1
    return 0
