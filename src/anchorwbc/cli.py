"""Command-line interface: ``anchorwbc <command> [options]``.

Every command that runs something (``stand``, ``walk``, ``campaign``, ``reproduce``,
``bench``) resolves its configuration tree (:mod:`anchorwbc.config`) from the defaults,
``--config FILE.yaml``, its flags and ``--set PATH=VALUE`` and validates it before anything
runs; ``anchorwbc config show COMMAND`` prints that tree.  Invalid input: exit 2 and one
line on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence

from anchorwbc.config.flags import (
    Alias,
    add_controller_flags,
    add_tree_options,
    default_of,
    user_layers,
)


def _add_media_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("media")
    g.add_argument("--video", metavar="FILE.mp4",
                   help="render the run headless to an MP4 (tracking camera, real-time speed)")
    g.add_argument("--viewer", action="store_true",
                   help="open MuJoCo's interactive viewer (needs a display)")


def _media(args: argparse.Namespace):
    from anchorwbc.media import RunMedia  # noqa: PLC0415

    media = RunMedia(video=args.video, viewer=args.viewer)
    return media if media.active else None


def _check_outputs(args: argparse.Namespace, tree) -> None:
    """The run's output directory and video file, checked before anything runs."""
    from anchorwbc.outputs import check_output_dir, check_output_file  # noqa: PLC0415

    check_output_dir(args.out, overwrite=args.overwrite, config=tree.to_dict())
    if args.video:
        check_output_file(args.video, flag="--video")


def _run_and_report(run_fn, tree, write_outputs, args: argparse.Namespace,
                    seconds: float) -> int:
    """Run a scenario with a progress line and the media options, write its outputs (also
    after Ctrl-C: what ran, marked ``interrupted``, exit 130), print the summary."""
    from anchorwbc.run_progress import RunProgress  # noqa: PLC0415

    progress = RunProgress(seconds, args.command, enabled=not args.no_progress)
    t0 = time.perf_counter()
    try:
        run = run_fn(tree, media=_media(args), on_step=progress)
    except KeyboardInterrupt:
        progress.close()
        print("anchorwbc: interrupted before the first control step; nothing written",
              file=sys.stderr)
        return 130
    progress.close()
    wall = time.perf_counter() - t0
    paths = write_outputs(run, args.out)
    print(json.dumps(run.summary, indent=2))
    interrupted = run.summary.get("interrupted", False)
    print(f"wall time {wall:.1f} s for {run.summary['duration_s']:.1f} s simulated"
          f"{' (interrupted)' if interrupted else ''}; wrote "
          f"{', '.join(str(p) for p in paths.values())}", file=sys.stderr)
    if interrupted:
        return 130
    return 1 if (args.fail_on_fall and run.summary["fell"]) else 0


# ------------------------------------------------------------------------------ trees
STAND_ALIASES = [Alias("seconds", "scenario", "seconds"),
                 Alias("reference", "scenario", "reference"),
                 Alias("transition", "scenario", "transition_s"),
                 Alias("target", "scenario", "target")]
GAIT_FIELDS = ("n_steps", "step_length", "step_width", "single_support", "double_support",
               "apex_height", "com_height")
WALK_ALIASES = [*(Alias(f, "gait", f) for f in GAIT_FIELDS),
                Alias("seconds", "scenario", "seconds"),
                Alias("turn", "scenario", "turn_per_step", math.radians),
                Alias("plan", "scenario", "plan_file"),
                Alias("early_touchdown", "scenario", "early_touchdown")]
BENCH_ALIASES = [Alias("seconds", "scenario", "seconds"), Alias("warmup", "scenario", "warmup")]


def _controllers(args: argparse.Namespace) -> list[str]:
    if getattr(args, "controllers", None):
        return [c.strip() for c in args.controllers.split(",") if c.strip()]
    return [getattr(args, "controller", None) or "proposed"]


def _tree(args: argparse.Namespace, command: str):
    """The resolved tree of ``command`` from the parsed arguments (validated)."""
    from anchorwbc.config import gait_preset_layer, resolve_command  # noqa: PLC0415

    controllers = _controllers(args)
    aliases: list[Alias] = list(getattr(args, "aliases", []))
    presets = [gait_preset_layer(args.preset)] if getattr(args, "preset", None) else []
    scenario = getattr(args, "scenario", None) if command == "campaign" else None
    bare = "scenario" if command == "campaign" else None
    layers = user_layers(args, aliases, controllers, bare_section=bare, presets=presets)
    if command == "campaign" and scenario is None:
        from anchorwbc.config import ConfigError  # noqa: PLC0415

        raise ConfigError("config show campaign needs a scenario, e.g. "
                          "`anchorwbc config show campaign push`")
    return resolve_command(command, controllers, layers, scenario=scenario)


# ------------------------------------------------------------------------------ commands
def _cmd_stand(args: argparse.Namespace) -> int:
    from anchorwbc.scenarios.stand import run_stand, write_outputs  # noqa: PLC0415

    tree = _tree(args, "stand")
    _check_outputs(args, tree)
    name, _ = tree.only_controller()
    opts = tree.scenario
    print(f"anchorwbc stand: {name} controller, {opts.seconds:g} s, reference "
          f"{opts.reference}, target {opts.target and list(opts.target)} m (feet frame)",
          file=sys.stderr)
    return _run_and_report(run_stand, tree, write_outputs, args, opts.seconds)


def _cmd_walk(args: argparse.Namespace) -> int:
    from anchorwbc.scenarios.walk import check_walk, run_walk, write_outputs  # noqa: PLC0415

    tree = _tree(args, "walk")
    name, _ = tree.only_controller()
    gait, opts = tree.gait, tree.scenario
    plan = check_walk(tree)  # plan errors before anything
    if args.export_plan:
        return _export_plan(tree, args.export_plan)
    _check_outputs(args, tree)
    if opts.plan_file:
        print(f"anchorwbc walk: {name} controller, plan {opts.plan_file} ({plan.n_steps} "
              f"steps), CoM height {gait.com_height} m", file=sys.stderr)
    else:
        print(f"anchorwbc walk: {name} controller, {gait.n_steps} steps of "
              f"{gait.step_length} m, CoM height {gait.com_height} m", file=sys.stderr)
    seconds = opts.seconds if opts.seconds is not None else float(plan.t_end)
    return _run_and_report(run_walk, tree, write_outputs, args, seconds)


def _export_plan(tree, path: str) -> int:
    from anchorwbc.outputs import check_output_file  # noqa: PLC0415
    from anchorwbc.scenarios.walk import export_plan  # noqa: PLC0415

    check_output_file(path, flag="--export-plan")
    plan = export_plan(tree, path)
    print(f"wrote {path}: {plan.n_steps} steps, {plan.t_end:g} s (walk it with --plan {path})",
          file=sys.stderr)
    return 0


def _capped_workers(args: argparse.Namespace) -> int:
    """``--workers``, capped at the usable CPUs for the local backend (with a note)."""
    from anchorwbc.experiments.runner import cap_workers  # noqa: PLC0415

    workers, note = cap_workers(args.workers, args.backend)
    if note:
        print(f"anchorwbc: note: {note}", file=sys.stderr)
    return workers


def _cmd_campaign(args: argparse.Namespace) -> int:
    import sqlite3  # noqa: PLC0415

    from anchorwbc.experiments.campaign import (  # noqa: PLC0415
        format_summary,
        run_scenario_campaign,
        validate_request,
    )
    from anchorwbc.experiments.runner import CampaignInterrupted  # noqa: PLC0415

    controllers = _controllers(args)
    workers = _capped_workers(args)
    validate_request(args.scenario, args.trials, controllers, workers, args.backend)
    tree = _tree(args, "campaign")
    try:
        summary = run_scenario_campaign(
            args.scenario, args.trials, controllers, args.seed, workers, args.backend,
            args.db, ray_address=args.ray_address, progress=not args.no_progress, tree=tree,
            retry_errors=not args.keep_errors)
    except CampaignInterrupted as exc:
        print(format_summary(args.scenario, exc.summary, args.db), file=sys.stderr)
        return 130
    except sqlite3.DatabaseError as exc:  # the file went bad while the campaign ran
        print(f"anchorwbc: error: {args.db}: {exc}", file=sys.stderr)
        return 2
    print(format_summary(args.scenario, summary, args.db))
    if summary.errors:
        print(f"anchorwbc: {summary.errors} of {summary.total} runs crashed (error column "
              f"of {args.db}); re-run to retry them" + ("" if args.keep_errors else
              ", or add --keep-errors to keep them"), file=sys.stderr)
        return 1
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from anchorwbc.experiments.report import write_report  # noqa: PLC0415

    try:
        path = write_report(args.db, args.out, campaign=args.campaign)
    except FileNotFoundError as exc:
        print(f"anchorwbc: error: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


def _cmd_campaigns(args: argparse.Namespace) -> int:
    from anchorwbc.experiments.inventory import format_inventory  # noqa: PLC0415

    print(format_inventory(args.db))
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from anchorwbc.experiments.reproduce import reproduce  # noqa: PLC0415
    from anchorwbc.experiments.runner import CampaignInterrupted  # noqa: PLC0415

    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    layers = user_layers(args)
    t0 = time.perf_counter()
    try:
        path = reproduce(args.out, workers=_capped_workers(args), quick=args.quick,
                         seed=args.seed,
                         backend=args.backend, ray_address=args.ray_address,
                         progress=not args.no_progress, layers=layers)
    except CampaignInterrupted:
        print(f"interrupted after {time.perf_counter() - t0:.0f} s; re-run the same command "
              "to resume", file=sys.stderr)
        return 130
    print(path)
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from anchorwbc.bench import format_report, run_bench  # noqa: PLC0415
    from anchorwbc.config import strict_json  # noqa: PLC0415
    from anchorwbc.peers import PeerUnavailable  # noqa: PLC0415

    tree = _tree(args, "bench")
    if args.json:
        from anchorwbc.outputs import check_output_file  # noqa: PLC0415

        check_output_file(args.json, flag="--json")
    opts = tree.scenario
    rates = "/".join(f"{c.control_rate:g}" for c in tree.controllers.values())
    print(f"anchorwbc bench: {', '.join(tree.controller_names)} at {rates} Hz, "
          f"{opts.warmup:g} s warm-up + {opts.seconds:g} s measured each"
          + (f", peer {args.peer}" if args.peer else ""), file=sys.stderr)
    t0 = time.perf_counter()
    try:
        result = run_bench(tree, peer=args.peer,
                           progress=lambda msg: print(f"  {msg}", file=sys.stderr))
    except PeerUnavailable as exc:
        print(f"anchorwbc: error: {exc}", file=sys.stderr)
        return 2
    print(format_report(result))
    if args.json:
        from pathlib import Path  # noqa: PLC0415

        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(strict_json(result), indent=2, allow_nan=False) + "\n",
                        encoding="utf-8")
        print(f"wrote {path}", file=sys.stderr)
    print(f"wall time {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


def _cmd_config_show(args: argparse.Namespace) -> int:
    from anchorwbc.config import COMMANDS, ConfigError  # noqa: PLC0415

    command, scenario = args.target_command, args.scenario
    if command not in COMMANDS:
        from anchorwbc.experiments.scenarios import scenario_names  # noqa: PLC0415

        if command not in scenario_names():
            raise ConfigError(f"config show {command}: unknown command; choose one of "
                              f"{', '.join(COMMANDS)} or a campaign scenario "
                              f"({', '.join(scenario_names())})")
        command, scenario = "campaign", command
    aliases = {"stand": STAND_ALIASES, "walk": WALK_ALIASES, "bench": BENCH_ALIASES}
    args.aliases = aliases.get(command, [])
    if command in ("stand", "walk"):
        args.aliases = [*args.aliases, *_controller_flag_aliases()]
    args.scenario = scenario
    if command in ("campaign", "bench", "reproduce") and not args.controllers:
        args.controllers = ",".join(_default_controllers(command))
    sys.stdout.write(_tree(args, command).to_yaml())
    return 0


def _controller_flag_aliases() -> list[Alias]:
    from anchorwbc.config.flags import controller_aliases  # noqa: PLC0415

    return [*controller_aliases(), Alias("world_rate", "world", "rate")]


def _default_controllers(command: str) -> tuple[str, ...]:
    """The controllers a command runs when none are named (campaign, bench, reproduce)."""
    from anchorwbc.experiments.campaign import DEFAULT_CONTROLLERS  # noqa: PLC0415

    return DEFAULT_CONTROLLERS


# ------------------------------------------------------------------------------ parsers
def _add_backend_options(p: argparse.ArgumentParser, workers: int) -> None:
    p.add_argument("--workers", type=int, default=workers,
                   help=f"worker processes / Ray tasks in flight ({workers})")
    p.add_argument("--backend", choices=["local", "ray"], default="local",
                   help="local process pool (default) or Ray")
    p.add_argument("--ray-address", default=None, help="Ray cluster address (default: local)")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")


def _add_experiment_parsers(sub: argparse._SubParsersAction) -> None:
    camp = sub.add_parser("campaign", help="run/resume a paired Monte-Carlo campaign of a "
                                           "Sec. IV scenario into a SQLite result file")
    camp.add_argument("scenario", help="a registered scenario: stand, stand_push, noise, push, "
                                       "terrain, model_error, high_com, or one of an installed "
                                       "package (entry points anchorwbc.scenarios)")
    camp.add_argument("--trials", type=int, required=True, help="number of trials")
    camp.add_argument("--controllers", default="proposed,standard",
                      help="comma-separated controllers (proposed,standard)")
    camp.add_argument("--seed", type=int, default=0, help="campaign seed (0)")
    camp.add_argument("--db", default="results.sqlite", help="result file (results.sqlite)")
    add_tree_options(camp)
    camp.add_argument("--keep-errors", action="store_true",
                      help="keep crashed trials as recorded (default: re-run them)")
    _add_backend_options(camp, workers=1)
    camp.set_defaults(func=_cmd_campaign, aliases=[])

    rep = sub.add_parser("report", help="write report.md and figures from a result file")
    rep.add_argument("--db", default="results.sqlite", help="result file (results.sqlite)")
    rep.add_argument("--out", default="out/report", help="output directory (out/report)")
    rep.add_argument("--campaign", metavar="ID",
                     help="report only this campaign (id or unique prefix; see campaigns)")
    rep.set_defaults(func=_cmd_report)

    lst = sub.add_parser("campaigns", help="list the campaigns of a result file")
    lst.add_argument("--db", default="results.sqlite", help="result file (results.sqlite)")
    lst.set_defaults(func=_cmd_campaigns)

    repro = sub.add_parser("reproduce", help="run all Sec. IV campaigns at the paper's counts "
                                             "into OUT/results.sqlite, then the report")
    repro.add_argument("--out", default="out/reproduce", help="output directory")
    repro.add_argument("--quick", action="store_true",
                       help="smoke run: 4 trials per Table II scenario, 6 noise trials")
    repro.add_argument("--seed", type=int, default=2021, help="campaign seed (2021)")
    add_tree_options(repro)
    _add_backend_options(repro, workers=2)
    repro.set_defaults(func=_cmd_reproduce)


def _add_bench_parser(sub: argparse._SubParsersAction) -> None:
    from anchorwbc.bench import BenchOptions  # noqa: PLC0415

    bench = sub.add_parser("bench", help="time the controllers' hot path closed loop at 1 kHz "
                                         "(optionally against TSID); see docs/performance.md")
    bench.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    bench.add_argument("--peer", choices=["tsid"], default=None,
                       help="replay the standard controller's states through the same QP in "
                            "TSID (needs pip install -e .[peers])")
    bench.add_argument("--seconds", type=float,
                       help="measured simulated time per controller [s] "
                            f"({default_of(BenchOptions, 'seconds'):g} = 6000 steps)")
    bench.add_argument("--warmup", type=float,
                       help="discarded simulated warm-up per controller [s] "
                            f"({default_of(BenchOptions, 'warmup'):g})")
    bench.add_argument("--controllers", default="proposed,standard",
                       help="comma-separated controllers (proposed,standard)")
    add_tree_options(bench)
    bench.set_defaults(func=_cmd_bench, aliases=BENCH_ALIASES)


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fail-on-fall", action="store_true",
                   help="exit 1 if the robot fell (default: exit 0, the summary says 'fell')")
    p.add_argument("--overwrite", action="store_true",
                   help="write into --out even if it holds another run's outputs")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")


def _add_stand_parser(sub: argparse._SubParsersAction) -> None:
    from anchorwbc.scenarios.stand import StandOptions  # noqa: PLC0415

    stand = sub.add_parser("stand", help="standing CoM regulation (paper Fig. 3)")
    d = StandOptions
    stand.add_argument("--seconds", type=float,
                       help=f"duration [s] ({default_of(d, 'seconds'):g})")
    stand.add_argument("--out", default="out/stand", help="output directory (out/stand)")
    stand.add_argument("--reference", choices=["smooth", "step"],
                       help="LIP reference: minimum-jerk transition or the paper's step "
                            f"({default_of(d, 'reference')})")
    stand.add_argument("--transition", type=float,
                       help="duration of the smooth transition [s] "
                            f"({default_of(d, 'transition_s'):g})")
    stand.add_argument("--target", type=float, nargs=3, metavar=("X", "Y", "Z"),
                       help="CoM target in the feet frame [m] "
                            f"({' '.join(f'{x:g}' for x in default_of(d, 'target'))})")
    stand.add_argument("--controller", default="proposed",
                       help="registered controller: proposed (default), standard, ...")
    _add_run_options(stand)
    aliases = add_controller_flags(stand)
    add_tree_options(stand)
    _add_media_options(stand)
    stand.set_defaults(func=_cmd_stand, aliases=[*STAND_ALIASES, *aliases])


def _add_walk_parser(sub: argparse._SubParsersAction) -> None:
    from anchorwbc.scenarios.walk import PRESETS, GaitParams  # noqa: PLC0415

    walk = sub.add_parser("walk", help="walk a footstep plan tracked through the LIP template")
    walk.add_argument("--controller", default="proposed",
                      help="registered controller: proposed (default), standard, ...")
    walk.add_argument("--preset", choices=list(PRESETS), default=None,
                      help="gait preset: default (8 x 0.5 m, 1 s + 1 s) or fast (0.4 m, "
                           "0.8+0.2 s); a layer under --config/--set")
    g = GaitParams
    walk.add_argument("--n-steps", type=int, dest="n_steps",
                      help=f"number of steps ({default_of(g, 'n_steps')})")
    walk.add_argument("--step-length", type=float,
                      help=f"swing-foot travel per step [m] ({default_of(g, 'step_length'):g})")
    walk.add_argument("--step-width", type=float,
                      help=f"lateral foot spacing [m] ({default_of(g, 'step_width'):g})")
    walk.add_argument("--single-support", type=float,
                      help=f"single-support time [s] ({default_of(g, 'single_support'):g})")
    walk.add_argument("--double-support", type=float,
                      help=f"double-support time [s] ({default_of(g, 'double_support'):g})")
    walk.add_argument("--apex-height", type=float,
                      help=f"swing apex height [m] ({default_of(g, 'apex_height'):g})")
    walk.add_argument("--com-height", type=float,
                      help=f"LIP CoM height [m] ({default_of(g, 'com_height'):g})")
    walk.add_argument("--seconds", type=float, default=None,
                      help="duration [s] (default: the whole plan)")
    walk.add_argument("--turn", type=float, default=None,
                      help="heading change per step [deg] for curved walking (0); sets "
                           "scenario.turn_per_step [rad]")
    walk.add_argument("--plan", metavar="PLAN.json",
                      help="walk a footstep plan from a JSON file (schema: "
                           "anchorwbc.planning.footsteps) instead of the generated one")
    walk.add_argument("--early-touchdown", action="store_const", const=True, default=None,
                      help="switch a swing foot to stance when it touches down early")
    walk.add_argument("--export-plan", metavar="PLAN.json",
                      help="write the footstep plan of the gait options (at the robot's feet) "
                           "to a JSON file and exit without walking")
    walk.add_argument("--out", default="out/walk", help="output directory (out/walk)")
    _add_run_options(walk)
    aliases = add_controller_flags(walk)
    add_tree_options(walk)
    _add_media_options(walk)
    walk.set_defaults(func=_cmd_walk, aliases=[*WALK_ALIASES, *aliases])


def _add_config_parser(sub: argparse._SubParsersAction) -> None:
    cfg = sub.add_parser("config", help="the configuration tree: `config show COMMAND` prints "
                                        "the resolved tree as YAML")
    csub = cfg.add_subparsers(dest="config_command", required=True)
    show = csub.add_parser("show", help="print the resolved tree of a command as YAML")
    show.add_argument("target_command", metavar="COMMAND",
                      help="stand, walk, bench, reproduce, campaign SCENARIO (or a campaign "
                           "scenario's name)")
    show.add_argument("scenario", nargs="?", default=None,
                      help="the campaign scenario (with COMMAND campaign)")
    show.add_argument("--controller", default=None, help="the controller of stand/walk")
    show.add_argument("--controllers", default=None,
                      help="comma-separated controllers (campaign, bench, reproduce)")
    show.add_argument("--preset", default=None, help="walk: gait preset")
    for flag in ("--control-rate", "--world-rate", "--kappa", "--kd", "--lip-gain", "--mu"):
        show.add_argument(flag, type=float, help=argparse.SUPPRESS)
    for flag in ("--solver", "--formulation", "--reference", "--plan"):
        show.add_argument(flag, help=argparse.SUPPRESS)
    add_tree_options(show)
    show.set_defaults(func=_cmd_config_show)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="anchorwbc",
        description="Template-based whole-body control with approximate-simulation guarantees "
                    "(Kurtz, Wensing, Lin, RA-L 2021).")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_stand_parser(sub)
    _add_walk_parser(sub)
    _add_experiment_parsers(sub)
    _add_bench_parser(sub)
    _add_config_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (ValueError, RuntimeError) as exc:
        print(f"anchorwbc: error: {one_line(str(exc))}", file=sys.stderr)
        return 2


def one_line(text: str) -> str:
    """``text`` with control characters (newlines of user input, ...) escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


if __name__ == "__main__":
    sys.exit(main())
