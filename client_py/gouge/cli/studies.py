"""The study commands: ``accuracy`` (runs its battery of sweeps), and the
tables and figures of finished sweeps: ``model-study``, ``delay-study``,
``shut-in-study``; ``extremes`` runs its battery of edge cases."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

from gouge.cli.registry import arg, command


def _print_table(name: str, study: Callable[[], str]) -> int:
    """Prints the table a study returns; a folder that is not what it reads
    ends in one line and exit status 2."""
    try:
        print(study())
    except ValueError as e:
        print(f"gouge {name}: {e}", file=sys.stderr)
        return 2
    return 0


def _with_archives(study: Callable[[Callable[[list], list]], str]) -> Callable[[], str]:
    """A study that reads sweep folders, given a resolver that turns its paths
    into sweep folders: study archives unpacked into a scratch folder that
    lives as long as the study (so OUT holds only what the study writes). A
    bad archive is a ValueError (ArchiveError) that _print_table reports."""
    import tempfile

    from gouge.sweep.archive import sweep_inputs

    def run() -> str:
        with tempfile.TemporaryDirectory(prefix="gouge-study-") as scratch:
            return study(lambda paths: sweep_inputs([Path(p) for p in paths], Path(scratch)))

    return run


@command("accuracy", "the speed knobs' price in accuracy: a battery over seeds at each knob setting "
                     "against the reference (resumable sweeps)",
         [arg("--out", required=True, help="folder of the battery's sweeps and its tables"),
          arg("--seeds", type=int, default=8, help="seeds per setting (at least 8 for the published frontier)"),
          arg("--members", nargs="+", help="battery members to run (default all)"),
          arg("--knobs", nargs="+", help="knobs to vary (dotted scene keys; default all)"),
          arg("--speeds", help="speed-ups measured by bench/knob_speeds.py, in place of the cases' timings"),
          arg("--figures", help="folder for the figures (default OUT/figures)"),
          arg("--markdown", help="also write the tables as Markdown to this file"),
          arg("--workers", type=int, help="workers of the embedded cluster (default: one per core)"),
          arg("--finished-only", action="store_true",
              help="run nothing: the tables and figures of the cases finished so far"),
          arg("--no-progress", action="store_true")], server=False)
def cmd_accuracy(args):
    from gouge import sweep
    from gouge.studies import accuracy

    try:
        table = accuracy.run(args.out, seeds=args.seeds, members=args.members, knobs=args.knobs,
                             cluster=sweep.Cluster(workers=args.workers),
                             progress=not args.no_progress, speeds=args.speeds, figures=args.figures,
                             finished_only=args.finished_only)
    except (ValueError, OSError) as e:
        print(f"gouge accuracy: {e}", file=sys.stderr)
        return 2
    print(accuracy.format_table(table))
    if args.markdown:
        Path(args.markdown).write_text(accuracy.format_markdown(table))


@command("model-study", "the fluid models (coupled, undrained, drained) against each other over "
                        "t_diff/zeta_v, from a finished steady-shear sweep over fluid.k_c x fluid.model",
         [arg("sweep", help="the sweep folder (e.g. of experiments/fluid-models-over-ratio.json)"),
          arg("--out", required=True, help="folder for model_cases.csv, model_summary.csv, "
                                           "models_vs_ratio.png")], server=False)
def cmd_model_study(args):
    from gouge.studies import models

    return _print_table("model-study", lambda: models.run(Path(args.sweep), Path(args.out)))


@command("delay-study", "the wet failure delay against diffusion time / momentum time, from finished "
                        "loop sweeps (tables, events and a figure)",
         [arg("wet", nargs="+", help="wet setup-B sweep folders or study archives (*.jsonl.gz; any k_c; "
                                     "grouped by k_c)"),
          arg("--dry", help="a dry setup-A sweep folder or study archive: its delay is drawn as the "
                            "acceleration time, its branch-3 λ gives the skeleton's momentum time"),
          arg("--out", required=True, help="folder for delay_cases.csv, delay_events.csv, "
                                           "delay_summary.csv, delay_vs_ratio.png")], server=False)
def cmd_delay_study(args):
    from gouge.studies import delay

    def study(inputs) -> str:
        wet = inputs(args.wet)
        dry = inputs([args.dry]) if args.dry else []
        if len(dry) > 1:
            raise ValueError(f"--dry {args.dry}: holds {len(dry)} sweeps; allowed: one dry sweep")
        return delay.run(wet, dry[0] if dry else None, Path(args.out))

    return _print_table("delay-study", _with_archives(study))


@command("lambda-study", "the branch-3 rate-strengthening λ over loop sweeps, dry and wet: against the hold, "
                         "sigma_n (in inertial-number units), the contacts' damping and t_diff/ζ_v, also "
                         "packing by packing (tables and figures)",
         [arg("folders", nargs="+", help="loop sweep folders or study archives (*.jsonl.gz), dry and wet"),
          arg("--out", required=True, help="folder for lambda_cases.csv, lambda_summary.csv, "
                                           "lambda_vs_ratio.png, lambda_vs_sigma.png")],
         server=False)
def cmd_lambda_study(args):
    from gouge.studies import rate_strengthening

    return _print_table("lambda-study", _with_archives(
        lambda inputs: rate_strengthening.run(inputs(args.folders), Path(args.out))))


@command("shut-in-study", "closed-loop shut-in outcomes over packings (arrest probability, slip, "
                          "peak V, pressure) from finished injection_control_family sweeps",
         [arg("folders", nargs="+", help="injection_control_family sweep folders or study archives (*.jsonl.gz)"),
          arg("--out", required=True, help="folder for shut_in_cases.csv, shut_in_summary.csv, "
                                           "slip_vs_threshold.png")], server=False)
def cmd_shut_in_study(args):
    from gouge.studies import shut_in

    return _print_table("shut-in-study", _with_archives(lambda inputs: shut_in.run(inputs(args.folders),
                                                                                 Path(args.out))))


@command("extremes", "the extremes battery: layers and loads at the edges of what is accepted, each "
                     "ending finite throughout or refused naming its rule",
         [arg("--out", required=True, help="folder of the cases' run files, extremes.json and extremes.md"),
          arg("--full", action="store_true", help="also the cases that take minutes (100k grains, 1e5 steps)"),
          arg("--case", nargs="+", dest="only", help="run only these cases"),
          arg("--cache", help="packing cache directory")], server=False)
def cmd_extremes(args):
    from gouge.studies import extremes

    try:
        outcomes = extremes.run(Path(args.out), full=args.full, only=args.only, cache=args.cache)
    except ValueError as e:
        print(f"gouge extremes: {e}", file=sys.stderr)
        return 2
    print(extremes.format_table(outcomes))
    failed = [o.name for o in outcomes if not o.passed]
    if failed:
        print(f"gouge extremes: {len(failed)} case(s) failed: {', '.join(failed)}", file=sys.stderr)
        return 1
