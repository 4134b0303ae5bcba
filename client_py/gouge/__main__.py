"""Command line: ``python -m gouge COMMAND [options]`` (see --help).

Each subcommand is one function registered with @command (gouge.cli.registry);
adding one means writing one function. The verbs that drive a running server
live in gouge.cli.live, the shut-in in gouge.cli.shut_in, the browser view in
gouge.dashboard.cli; the experiment verbs (demo, loop, plot) are here.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gouge.cli import keygen, live, shut_in  # noqa: F401  (registers their commands)
from gouge.dashboard import cli as dashboard_cli  # noqa: F401
from gouge.cli.registry import COMMANDS, DEFAULT_ENDPOINT, START_HINT, arg, command

_LOOP_ARGS = [
    arg("--out", default="build/loop", help="output directory (run.h5, results.json, PNGs)"),
    arg("--step-fraction", type=float, help="load step / sigma_n [-]"),
    arg("--hold", type=float, help="minimum hold of a step [t0]"),
    arg("--max-hold", type=float, help="maximum hold of a step [t0]"),
    arg("--window", type=float, help="steady/arrest window [t0]"),
    arg("--sample-every", type=float, help="query interval [t0]"),
    arg("--cycles", type=int, help="load cycles"),
    arg("--cache", help="packing cache directory")]


def _settings(args, base):
    """LoopSettings from `base` with the options given on the command line."""
    import dataclasses

    changes = {name: getattr(args, name) for name in
               ("step_fraction", "hold", "max_hold", "window", "sample_every", "cycles")
               if getattr(args, name, None) is not None}
    if getattr(args, "setup", None):
        changes["setup"] = args.setup
    return dataclasses.replace(base, **changes)


def _experiment(args, scene, base, name):
    from pathlib import Path

    from gouge import experiments

    settings = _settings(args, base)
    print(f"{name}: setup {settings.setup} on {scene if isinstance(scene, str) else scene['name']}, "
          f"output in {args.out}", flush=True)
    results = experiments.run_experiment(scene, settings, Path(args.out), command=name,
                                         printer=lambda line: print(line, flush=True),
                                         cache=args.cache)
    print(experiments.summary(results))
    print(f"wrote {Path(args.out) / 'results.json'}, {Path(args.out) / 'run.h5'} and "
          f"{len(results['figures'])} figures")


@command("demo", "wet hysteresis loop (setup B) on default-wet: run.h5, results.json, figures",
         [arg("--out", default="build/demo", help="output directory"),
          arg("--quick", action="store_true", help="small layer, coarse steps (about a minute)"),
          arg("--cache", help="packing cache directory")], server=False)
def cmd_demo(args):
    from gouge import experiments

    if args.quick:
        return _experiment(args, experiments.QUICK_WET_SCENE, experiments.QUICK_SETTINGS, "demo")
    return _experiment(args, "default-wet", experiments.DEMO_SETTINGS, "demo")


@command("loop", "hysteresis loop (setup A: tau stepped; B: p_inj stepped) on any scene",
         [arg("--scene", required=True, help="built-in name or scene JSON file"),
          arg("--setup", choices=["A", "B"], required=True), *_LOOP_ARGS], server=False)
def cmd_loop(args):
    from gouge import experiments

    return _experiment(args, args.scene, experiments.DEMO_SETTINGS, "loop")


@command("plot", "figures and results.json from a run file",
         [arg("run_file", help="RUN.h5"), arg("--out", help="output directory (default: next to it)"),
          arg("--window", type=float, help="steady/arrest window [t0] of the loop"),
          arg("--sample-every", type=float, help="query interval [t0] of the loop")], server=False)
def cmd_plot(args):
    from pathlib import Path

    from gouge import experiments

    out = Path(args.out) if args.out else Path(args.run_file).parent
    results = experiments.plot_run(Path(args.run_file), out, _settings(args, experiments.DEMO_SETTINGS))
    print(experiments.summary(results))
    print(f"wrote {out / 'results.json'} and {len(results['figures'])} figures")


from gouge.sweep.cli import ARGUMENTS as _SWEEP_ARGUMENTS  # noqa: E402  (no heavy imports)


@command("sweep", "run a sweep spec over seeds and parameters on Dask (resumable); "
                  "'sweep status DIR' reports on one", _SWEEP_ARGUMENTS, server=False)
def cmd_sweep(args):
    from gouge.sweep.cli import main as sweep_main

    return sweep_main(args)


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
    from gouge import accuracy, sweep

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
    from pathlib import Path

    from gouge import model_study

    try:
        print(model_study.run(Path(args.sweep), Path(args.out)))
    except ValueError as e:
        print(f"gouge model-study: {e}", file=sys.stderr)
        return 2


@command("delay-study", "the wet failure delay against diffusion time / momentum time, from finished "
                        "loop sweeps (tables, events and a figure)",
         [arg("wet", nargs="+", help="wet setup-B sweep folders (any k_c; grouped by k_c)"),
          arg("--dry", help="a dry setup-A sweep folder: its delay is drawn as the acceleration time"),
          arg("--out", required=True, help="folder for delay_cases.csv, delay_events.csv, "
                                           "delay_summary.csv, delay_vs_ratio.png")], server=False)
def cmd_delay_study(args):
    from pathlib import Path

    from gouge import delay_study

    try:
        print(delay_study.run([Path(w) for w in args.wet], Path(args.dry) if args.dry else None,
                              Path(args.out)))
    except ValueError as e:
        print(f"gouge delay-study: {e}", file=sys.stderr)
        return 2


@command("shut-in-study", "closed-loop shut-in outcomes over packings (arrest probability, slip, "
                          "peak V, pressure) from finished injection_control_family sweeps",
         [arg("folders", nargs="+", help="injection_control_family sweep folders"),
          arg("--out", required=True, help="folder for shut_in_cases.csv, shut_in_summary.csv, "
                                           "slip_vs_threshold.png")], server=False)
def cmd_shut_in_study(args):
    from pathlib import Path

    from gouge import shut_in_study

    try:
        print(shut_in_study.run([Path(f) for f in args.folders], Path(args.out)))
    except ValueError as e:
        print(f"gouge shut-in-study: {e}", file=sys.stderr)
        return 2


@command("extremes", "the extremes battery: layers and loads at the edges of what is accepted, each "
                     "ending finite throughout or refused naming its rule",
         [arg("--out", required=True, help="folder of the cases' run files, extremes.json and extremes.md"),
          arg("--full", action="store_true", help="also the cases that take minutes (100k grains, 1e5 steps)"),
          arg("--case", nargs="+", dest="only", help="run only these cases"),
          arg("--cache", help="packing cache directory")], server=False)
def cmd_extremes(args):
    from pathlib import Path

    from gouge import extremes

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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m gouge",
        description="Drive a gouge-server. Numbers without a unit are nondimensional (stress E, "
                    "time t0, length d̄); set-load, run and shut-in also take SI values with a "
                    "unit (3.2MPa, 10ms).",
        epilog=f"Server verbs talk to --endpoint (default {DEFAULT_ENDPOINT}); with no server "
               f"there, {START_HINT}.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (function, help_text, arguments, server) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if server:
            p.add_argument("--endpoint", default=DEFAULT_ENDPOINT,
                           help="command socket of the server (default %(default)s)")
            p.add_argument("--timeout", type=float, default=10.0,
                           help="reply timeout [s] (stream: longest silence; 0 = none) "
                                "(default %(default)s)")
            p.add_argument("--keys", help="client key folder (NAME.key_secret + server.key) "
                                          "for a server started with --keys")
        for flags, options in arguments:
            p.add_argument(*flags, **options)
        p.set_defaults(function=function)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from gouge.errors import GougeError, ServerTimeout

    try:
        return args.function(args) or 0
    except ServerTimeout as e:
        print(f"gouge: {e}: is a server running there? {START_HINT}", file=sys.stderr)
        return 1
    except (GougeError, ValueError, OSError) as e:
        # Every mistake a person can make ends in one line, never a traceback.
        print(f"gouge: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
