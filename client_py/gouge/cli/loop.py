"""The loop commands: ``demo`` (the wet loop on default-wet, or a quick one),
``loop`` (setup A or B on any scene) and ``plot`` (figures and results.json
from a run file)."""
from __future__ import annotations

from pathlib import Path

from gouge.cli.registry import arg, command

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
    from gouge.studies import loop as loop_study

    settings = _settings(args, base)
    print(f"{name}: setup {settings.setup} on {scene if isinstance(scene, str) else scene['name']}, "
          f"output in {args.out}", flush=True)
    results = loop_study.run_experiment(scene, settings, Path(args.out), command=name,
                                        printer=lambda line: print(line, flush=True), cache=args.cache)
    print(loop_study.summary(results))
    print(f"wrote {Path(args.out) / 'results.json'}, {Path(args.out) / 'run.h5'} and "
          f"{len(results['figures'])} figures")


@command("demo", "wet hysteresis loop (setup B) on default-wet: run.h5, results.json, figures",
         [arg("--out", default="build/demo", help="output directory"),
          arg("--quick", action="store_true", help="small layer, coarse steps (about a minute)"),
          arg("--cache", help="packing cache directory")], server=False)
def cmd_demo(args):
    from gouge.protocols import loop as loop_settings

    if args.quick:
        return _experiment(args, loop_settings.QUICK_WET_SCENE, loop_settings.QUICK_SETTINGS, "demo")
    return _experiment(args, "default-wet", loop_settings.DEMO_SETTINGS, "demo")


@command("loop", "hysteresis loop (setup A: tau stepped; B: p_inj stepped) on any scene",
         [arg("--scene", required=True, help="built-in name or scene JSON file"),
          arg("--setup", choices=["A", "B"], required=True), *_LOOP_ARGS], server=False)
def cmd_loop(args):
    from gouge.protocols import loop as loop_settings

    return _experiment(args, args.scene, loop_settings.DEMO_SETTINGS, "loop")


@command("plot", "figures and results.json from a run file",
         [arg("run_file", help="RUN.h5"), arg("--out", help="output directory (default: next to it)"),
          arg("--window", type=float, help="steady/arrest window [t0] of the loop"),
          arg("--sample-every", type=float, help="query interval [t0] of the loop")], server=False)
def cmd_plot(args):
    from gouge.protocols import loop as loop_settings
    from gouge.studies import loop as loop_study

    out = Path(args.out) if args.out else Path(args.run_file).parent
    results = loop_study.plot_run(Path(args.run_file), out, _settings(args, loop_settings.DEMO_SETTINGS))
    print(loop_study.summary(results))
    print(f"wrote {out / 'results.json'} and {len(results['figures'])} figures")
