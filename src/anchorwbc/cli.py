"""Command-line interface: ``anchorwbc <command> [options]``."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence


def _add_controller_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("controller")
    g.add_argument("--control-rate", type=float, default=200.0, help="QP rate [Hz] (200)")
    g.add_argument("--world-rate", type=float, default=1000.0, help="simulation rate [Hz] (1000)")
    g.add_argument("--kappa", type=float, default=5000.0, help="κ of interface (8) (5000)")
    g.add_argument("--kd", type=float, default=1000.0, help="K_D = kd·I of (8) (1000)")
    g.add_argument("--lip-gain", type=float, default=-15.0,
                   help="K = lip_gain·I of interface (4), must be negative (-15)")
    g.add_argument("--solver", choices=["daqp", "proxqp"], default="daqp")
    g.add_argument("--formulation", choices=["reduced", "full"], default="reduced",
                   help="constraint (18): 3-row reduced form (default) or the paper's full form")
    g.add_argument("--mu", type=float, default=0.7, help="friction coefficient in the QP (0.7)")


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


def _controller_config(args: argparse.Namespace):
    """The chosen controller's configuration from the command line: the shared options
    (rate, solver, μ) for every controller, the interface options for ``proposed`` and
    ``passive``; None
    for a third-party controller (its defaults)."""
    from anchorwbc.controllers import PassiveConfig, ProposedConfig, StandardConfig  # noqa

    shared = {"control_rate": args.control_rate, "solver": args.solver, "mu": args.mu}
    if args.controller in ("proposed", "passive"):
        cls = PassiveConfig if args.controller == "passive" else ProposedConfig
        return cls(kappa=args.kappa, kd=args.kd, lip_gain=args.lip_gain,
                   formulation=args.formulation, **shared)
    if args.controller == "standard":
        return StandardConfig(**shared)
    return None


def _run_and_report(run_fn, config, write_outputs, args: argparse.Namespace) -> int:
    """Run a scenario with the media options, write its outputs, print the summary."""
    t0 = time.perf_counter()
    run = run_fn(config, media=_media(args))
    wall = time.perf_counter() - t0
    paths = write_outputs(run, args.out)
    print(json.dumps(run.summary, indent=2))
    print(f"wall time {wall:.1f} s for {run.summary['duration_s']:.1f} s simulated; wrote "
          f"{', '.join(str(p) for p in paths.values())}", file=sys.stderr)
    return 1 if (args.fail_on_fall and run.summary["fell"]) else 0


def _cmd_stand(args: argparse.Namespace) -> int:
    from anchorwbc.scenarios.stand import StandConfig, run_stand, write_outputs  # noqa: PLC0415

    config = StandConfig(seconds=args.seconds, reference=args.reference,
                         transition_s=args.transition, world_rate=args.world_rate,
                         target=tuple(args.target), controller=args.controller,
                         controller_config=_controller_config(args))
    print(f"anchorwbc stand: {args.controller} controller, {args.seconds:g} s, reference "
          f"{args.reference}, target {list(args.target)} m (feet frame)", file=sys.stderr)
    return _run_and_report(run_stand, config, write_outputs, args)


def _cmd_walk(args: argparse.Namespace) -> int:
    from dataclasses import replace  # noqa: PLC0415

    from anchorwbc.scenarios.walk import PRESETS, WalkConfig, run_walk, write_outputs  # noqa

    gait = PRESETS[args.preset]
    overrides = {k: getattr(args, k) for k in ("n_steps", "step_length", "step_width",
                                               "single_support", "double_support",
                                               "apex_height", "com_height")
                 if getattr(args, k) is not None}
    gait = replace(gait, **overrides)
    config = WalkConfig(controller=args.controller, gait=gait, seconds=args.seconds,
                        world_rate=args.world_rate, control_rate=args.control_rate,
                        early_touchdown=args.early_touchdown,
                        controller_config=_controller_config(args),
                        turn_per_step=math.radians(args.turn), plan_file=args.plan)
    print(f"anchorwbc walk: {args.controller} controller, {gait.n_steps} steps of "
          f"{gait.step_length} m, CoM height {gait.com_height} m", file=sys.stderr)
    return _run_and_report(run_walk, config, write_outputs, args)


def _cmd_campaign(args: argparse.Namespace) -> int:
    from anchorwbc.experiments.campaign import (  # noqa: PLC0415
        format_summary,
        parse_overrides,
        run_scenario_campaign,
    )
    from anchorwbc.experiments.runner import CampaignInterrupted  # noqa: PLC0415

    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    try:
        summary = run_scenario_campaign(
            args.scenario, args.trials, controllers, args.seed, args.workers, args.backend,
            args.db, ray_address=args.ray_address, overrides=parse_overrides(args.set),
            progress=not args.no_progress)
    except CampaignInterrupted as exc:
        print(format_summary(args.scenario, exc.summary, args.db), file=sys.stderr)
        return 130
    print(format_summary(args.scenario, summary, args.db))
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from anchorwbc.experiments.report import write_report  # noqa: PLC0415

    try:
        path = write_report(args.db, args.out)
    except FileNotFoundError as exc:
        print(f"anchorwbc: error: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from anchorwbc.experiments.reproduce import reproduce  # noqa: PLC0415
    from anchorwbc.experiments.runner import CampaignInterrupted  # noqa: PLC0415

    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    t0 = time.perf_counter()
    try:
        path = reproduce(args.out, workers=args.workers, quick=args.quick, seed=args.seed,
                         backend=args.backend, ray_address=args.ray_address,
                         progress=not args.no_progress)
    except CampaignInterrupted:
        print(f"interrupted after {time.perf_counter() - t0:.0f} s; re-run the same command "
              "to resume", file=sys.stderr)
        return 130
    print(path)
    return 0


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
    camp.add_argument("scenario", help="stand, stand_push, noise, push, terrain, model_error "
                                       "or high_com")
    camp.add_argument("--trials", type=int, required=True, help="number of trials")
    camp.add_argument("--controllers", default="proposed,standard",
                      help="comma-separated controllers (proposed,standard)")
    camp.add_argument("--seed", type=int, default=0, help="campaign seed (0)")
    camp.add_argument("--db", default="results.sqlite", help="result file (results.sqlite)")
    camp.add_argument("--set", action="append", metavar="KEY=VALUE",
                      help="scenario option override (JSON value), repeatable")
    _add_backend_options(camp, workers=1)
    camp.set_defaults(func=_cmd_campaign)

    rep = sub.add_parser("report", help="write report.md and figures from a result file")
    rep.add_argument("--db", default="results.sqlite", help="result file (results.sqlite)")
    rep.add_argument("--out", default="out/report", help="output directory (out/report)")
    rep.set_defaults(func=_cmd_report)

    repro = sub.add_parser("reproduce", help="run all Sec. IV campaigns at the paper's counts "
                                             "into OUT/results.sqlite, then the report")
    repro.add_argument("--out", default="out/reproduce", help="output directory")
    repro.add_argument("--quick", action="store_true",
                       help="smoke run: 4 trials per Table II scenario, 6 noise trials")
    repro.add_argument("--seed", type=int, default=2021, help="campaign seed (2021)")
    _add_backend_options(repro, workers=2)
    repro.set_defaults(func=_cmd_reproduce)


def _cmd_bench(args: argparse.Namespace) -> int:
    from anchorwbc.bench import BenchConfig, format_report, run_bench  # noqa: PLC0415
    from anchorwbc.peers import PeerUnavailable  # noqa: PLC0415

    controllers = tuple(c.strip() for c in args.controllers.split(",") if c.strip())
    config = BenchConfig(controllers=controllers, seconds=args.seconds, warmup=args.warmup,
                         peer=args.peer)
    print(f"anchorwbc bench: {', '.join(controllers)} at 1 kHz, {args.warmup:g} s warm-up + "
          f"{args.seconds:g} s measured each" + (f", peer {args.peer}" if args.peer else ""),
          file=sys.stderr)
    t0 = time.perf_counter()
    try:
        result = run_bench(config, progress=lambda msg: print(f"  {msg}", file=sys.stderr))
    except PeerUnavailable as exc:
        print(f"anchorwbc: error: {exc}", file=sys.stderr)
        return 2
    print(format_report(result))
    if args.json:
        from pathlib import Path  # noqa: PLC0415

        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {path}", file=sys.stderr)
    print(f"wall time {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


def _add_bench_parser(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser("bench", help="time the controllers' hot path closed loop at 1 kHz "
                                         "(optionally against TSID); see docs/performance.md")
    bench.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    bench.add_argument("--peer", choices=["tsid"], default=None,
                       help="replay the standard controller's states through the same QP in "
                            "TSID (needs pip install -e .[peers])")
    bench.add_argument("--seconds", type=float, default=6.0,
                       help="measured simulated time per controller [s] (6 = 6000 steps)")
    bench.add_argument("--warmup", type=float, default=0.5,
                       help="discarded simulated warm-up per controller [s] (0.5)")
    bench.add_argument("--controllers", default="proposed,standard",
                       help="comma-separated controllers (proposed,standard)")
    bench.set_defaults(func=_cmd_bench)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="anchorwbc",
        description="Template-based whole-body control with approximate-simulation guarantees "
                    "(Kurtz, Wensing, Lin, RA-L 2021).")
    sub = parser.add_subparsers(dest="command", required=True)
    stand = sub.add_parser("stand", help="standing CoM regulation (paper Fig. 3)")
    stand.add_argument("--seconds", type=float, default=4.0, help="duration [s] (4)")
    stand.add_argument("--out", default="out/stand", help="output directory (out/stand)")
    stand.add_argument("--reference", choices=["smooth", "step"], default="smooth",
                       help="LIP reference: minimum-jerk transition (default) or the paper's step")
    stand.add_argument("--transition", type=float, default=1.0,
                       help="duration of the smooth transition [s] (1)")
    stand.add_argument("--target", type=float, nargs=3, default=[-0.01, 0.05, 0.85],
                       metavar=("X", "Y", "Z"), help="CoM target in the feet frame [m]")
    stand.add_argument("--controller", default="proposed",
                       help="registered controller: proposed (default) or standard")
    stand.add_argument("--fail-on-fall", action="store_true", help="exit 1 if the robot fell")
    _add_controller_options(stand)
    _add_media_options(stand)
    stand.set_defaults(func=_cmd_stand)

    walk = sub.add_parser("walk", help="walk a footstep plan tracked through the LIP template")
    walk.add_argument("--controller", default="proposed",
                      help="registered controller: proposed (default) or standard")
    walk.add_argument("--preset", choices=["default", "fast"], default="default",
                      help="gait preset: default (8 x 0.5 m, 1 s + 1 s) or fast (0.4 m, 0.8+0.2 s)")
    walk.add_argument("--n-steps", type=int, dest="n_steps")
    walk.add_argument("--step-length", type=float, help="swing-foot travel per step [m]")
    walk.add_argument("--step-width", type=float, help="lateral foot spacing [m]")
    walk.add_argument("--single-support", type=float, help="single-support time [s]")
    walk.add_argument("--double-support", type=float, help="double-support time [s]")
    walk.add_argument("--apex-height", type=float, help="swing apex height [m]")
    walk.add_argument("--com-height", type=float, help="LIP CoM height [m]")
    walk.add_argument("--seconds", type=float, default=None,
                      help="duration [s] (default: the whole plan)")
    walk.add_argument("--turn", type=float, default=0.0,
                      help="heading change per step [deg] for curved walking (0)")
    walk.add_argument("--plan", metavar="PLAN.json",
                      help="walk a footstep plan from a JSON file (schema: "
                           "anchorwbc.planning.footsteps) instead of the generated one")
    walk.add_argument("--early-touchdown", action="store_true",
                      help="switch a swing foot to stance when it touches down early")
    walk.add_argument("--out", default="out/walk", help="output directory (out/walk)")
    walk.add_argument("--fail-on-fall", action="store_true", help="exit 1 if the robot fell")
    _add_controller_options(walk)
    _add_media_options(walk)
    walk.set_defaults(func=_cmd_walk)
    _add_experiment_parsers(sub)
    _add_bench_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (ValueError, RuntimeError) as exc:
        print(f"anchorwbc: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
