"""The paper's experiments (Section IV) as named, seeded scenarios.

Every scenario has a deterministic draw ``draw(trial, seed, config) -> disturbance`` (a
JSON-serialisable dict; trial i uses the same draw for every controller, so comparisons
are paired) and a runner ``run(controller, disturbance, config) -> metrics``.  Disturbances
act on the *world* only (pushes, bricks, true link masses, estimator noise); the
controller always keeps the nominal model.

Scenarios and their success criteria:

* ``stand`` — Fig. 3: standing CoM regulation to [-0.01, 0.05, 0.85] m (feet frame);
  success: no fall and final ‖y1 − y3‖ < 1 cm.
* ``noise`` — Table I: floating-base estimation noise at level ``trial mod 6``; success:
  walks 5 s without falling.
* ``push`` — Table II: one torso push at t ~ U[1, 3.5] s, |F| ~ U[400, 600] N for 0.05 s,
  along +y or −y with probability ½; success: walks 5 s.
* ``terrain`` — Table II: 15 fixed bricks, x ∈ [0.25, 1.5] m, y ∈ [−0.3, 0.3] m, random
  yaw, footprint 0.10-0.20 × 0.06-0.12 m (smaller than the 0.27 × 0.16 m sole), tops 5-20 mm
  above the ground; success: both soles pass the last brick without a fall.
* ``model_error`` — Table II: true link masses m_i ← max(δ, m_i + m_i r), r ~ N(0, 0.5)
  independently per link, δ = 0.01 kg; success: walks 5 s.
* ``high_com`` — Table III: CoM height (0.95, 1.00, 1.02, 1.05)[trial mod 4] m; success:
  walks 5 s; ∫τᵀτ dt is recorded.
* ``stand_push`` — Fig. 4: standing, 800 N along −y at t = 2 s for 0.05 s; success: no
  fall in 5 s.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from anchorwbc.estimation import NoisyEstimator
from anchorwbc.robots.description import SIDES, valkyrie
from anchorwbc.robots.mjcf import TerrainBox
from anchorwbc.world import Push, WorldConfig

NOISE_LEVELS = (  # Table I: (σp [mm], σr [deg], σv [mm/s])
    (3.0, 0.5, 14.2), (3.7, 0.5, 18.5), (26.0, 0.9, 82.2), (34.9, 0.9, 107.8),
    (40.0, 1.5, 200.0), (50.0, 1.5, 250.0),
)
COM_HEIGHTS = (0.95, 1.00, 1.02, 1.05)  # Table III [m]

DEFAULTS: dict[str, dict[str, Any]] = {
    "stand": {"seconds": 4.0},
    "noise": {"seconds": 5.0},
    "push": {"seconds": 5.0, "t_range": [1.0, 3.5], "force_range": [400.0, 600.0],
             "duration": 0.05, "body": "torso"},
    "terrain": {"n_bricks": 15, "x_range": [0.25, 1.5], "y_range": [-0.3, 0.3],
                "length_range": [0.10, 0.20], "width_range": [0.06, 0.12],
                "height_range": [0.005, 0.020], "seconds": 16.0},
    "model_error": {"seconds": 5.0, "sigma": 0.5, "delta": 0.01},
    "high_com": {"seconds": 5.0},
    "stand_push": {"seconds": 5.0, "force": 800.0, "t_push": 2.0, "duration": 0.05},
}


@dataclass(frozen=True)
class Scenario:
    name: str
    draw: Callable[[int, int, dict], dict]
    run: Callable[[str, dict, dict], dict]


# --------------------------------------------------------------------------- draws
def _rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


def draw_none(trial: int, seed: int, cfg: dict) -> dict:
    return {}


def draw_noise(trial: int, seed: int, cfg: dict) -> dict:
    level = trial % len(NOISE_LEVELS)
    sp, sr, sv = NOISE_LEVELS[level]
    return {"level": level, "sigma_p_mm": sp, "sigma_r_deg": sr, "sigma_v_mm_s": sv,
            "noise_seed": int(seed)}


def draw_push(trial: int, seed: int, cfg: dict) -> dict:
    rng = _rng(seed)
    t = float(rng.uniform(*cfg["t_range"]))
    magnitude = float(rng.uniform(*cfg["force_range"]))
    sign = 1.0 if rng.random() < 0.5 else -1.0
    return {"t": t, "magnitude_n": magnitude, "direction_y": sign,
            "duration_s": cfg["duration"], "body": cfg["body"]}


def draw_terrain(trial: int, seed: int, cfg: dict) -> dict:
    rng = _rng(seed)
    n = int(cfg["n_bricks"])
    bricks = []
    for _ in range(n):
        length = float(rng.uniform(*cfg["length_range"]))
        width = float(rng.uniform(*cfg["width_range"]))
        height = float(rng.uniform(*cfg["height_range"]))
        bricks.append({"x": float(rng.uniform(*cfg["x_range"])),
                       "y": float(rng.uniform(*cfg["y_range"])),
                       "yaw": float(rng.uniform(-np.pi, np.pi)),
                       "length": length, "width": width, "height": height})
    return {"bricks": bricks}


def draw_model_error(trial: int, seed: int, cfg: dict) -> dict:
    rng = _rng(seed)
    desc = valkyrie()
    masses = {}
    for name, link in desc.links.items():
        r = float(rng.normal(0.0, cfg["sigma"]))
        masses[name] = max(cfg["delta"], link.mass + link.mass * r)
    return {"link_masses": masses, "total_mass_kg": float(sum(masses.values()))}


def draw_high_com(trial: int, seed: int, cfg: dict) -> dict:
    return {"com_height": COM_HEIGHTS[trial % len(COM_HEIGHTS)]}


def bricks_to_terrain(bricks: list[dict]) -> tuple[TerrainBox, ...]:
    """Bricks as fixed boxes resting on the ground (z of the top = height)."""
    return tuple(TerrainBox((b["x"], b["y"], b["height"] / 2),
                            (b["length"] / 2, b["width"] / 2, b["height"] / 2), b["yaw"])
                 for b in bricks)


# --------------------------------------------------------------------------- runs
def _walk(controller: str, cfg: dict, world_config: WorldConfig | None = None,
          com_height: float | None = None, estimator=None, seconds: float | None = None,
          stop_when=None) -> tuple[Any, Any]:
    from anchorwbc.scenarios.walk import GaitParams, WalkConfig, build_walk  # noqa: PLC0415
    from anchorwbc.simulation import run_closed_loop  # noqa: PLC0415

    gait = GaitParams() if com_height is None else replace(GaitParams(), com_height=com_height)
    wc = WalkConfig(controller=controller, gait=gait)
    world, ctrl, plan, lip, schedule, reference = build_walk(wc, world_config=world_config)
    result = run_closed_loop(world, ctrl, reference, seconds or cfg["seconds"],
                             estimator=estimator, stop_when=stop_when)
    return result, ctrl


def _finish(result, ctrl, t0: float, success: bool, extra: dict | None = None,
            theorem1: bool = False) -> dict:
    """The trial's metrics; ``theorem1``: the scenario meets Theorem 1's assumptions (no
    push, noise, model error or terrain: ``stand`` and ``high_com``)."""
    from anchorwbc.experiments.metrics import run_metrics  # noqa: PLC0415

    metrics = run_metrics(result, ctrl, time.perf_counter() - t0, theorem1_assumptions=theorem1)
    metrics["success"] = bool(success)
    if not success and metrics.get("failure_reason") is None:
        metrics["failure_reason"] = "criterion not met"
    metrics.update(extra or {})
    return metrics


def run_noise(controller: str, dist: dict, cfg: dict) -> dict:
    t0 = time.perf_counter()
    est = NoisyEstimator(dist["sigma_p_mm"] * 1e-3, np.radians(dist["sigma_r_deg"]),
                         dist["sigma_v_mm_s"] * 1e-3, seed=dist["noise_seed"])
    result, ctrl = _walk(controller, cfg, estimator=est)
    return _finish(result, ctrl, t0, not result.fell)


def run_push(controller: str, dist: dict, cfg: dict) -> dict:
    t0 = time.perf_counter()
    push = Push((0.0, dist["direction_y"] * dist["magnitude_n"], 0.0), dist["t"],
                dist["duration_s"], dist["body"])
    result, ctrl = _walk(controller, cfg, world_config=WorldConfig(pushes=(push,)))
    return _finish(result, ctrl, t0, not result.fell)


def run_terrain(controller: str, dist: dict, cfg: dict) -> dict:
    t0 = time.perf_counter()
    terrain = bricks_to_terrain(dist["bricks"])
    x_last = max(b["x"] + 0.5 * max(b["length"], b["width"]) for b in dist["bricks"])

    def past_bricks(world) -> bool:
        return all(world.sole_pose(s)[0][0] > x_last + 0.05 for s in SIDES)

    result, ctrl = _walk(controller, cfg, world_config=WorldConfig(terrain=terrain),
                         stop_when=past_bricks)
    passed = not result.fell and past_bricks(result.world)
    return _finish(result, ctrl, t0, passed, {"x_last_brick_m": x_last})


def run_model_error(controller: str, dist: dict, cfg: dict) -> dict:
    t0 = time.perf_counter()
    masses = tuple(sorted(dist["link_masses"].items()))
    result, ctrl = _walk(controller, cfg, world_config=WorldConfig(link_masses=masses))
    return _finish(result, ctrl, t0, not result.fell)


def run_high_com(controller: str, dist: dict, cfg: dict) -> dict:
    t0 = time.perf_counter()
    result, ctrl = _walk(controller, cfg, com_height=dist["com_height"])
    return _finish(result, ctrl, t0, not result.fell, {"series": _series(result)},
                   theorem1=True)


def run_stand(controller: str, dist: dict, cfg: dict) -> dict:
    from anchorwbc.scenarios.stand import StandConfig  # noqa: PLC0415
    from anchorwbc.scenarios.stand import run_stand as stand

    t0 = time.perf_counter()
    run = stand(StandConfig(seconds=cfg["seconds"], controller=controller))
    ok = not run.result.fell and run.summary["final_com_error_m"] < 0.01
    return _finish(run.result, _StandCtl(run), t0, ok, {"series": _series(run.result)},
                   theorem1=True)


def run_stand_push(controller: str, dist: dict, cfg: dict) -> dict:
    from anchorwbc.scenarios.stand import StandConfig  # noqa: PLC0415
    from anchorwbc.scenarios.stand import run_stand as stand

    t0 = time.perf_counter()
    push = Push((0.0, -cfg["force"], 0.0), cfg["t_push"], cfg["duration"], "torso")
    run = stand(StandConfig(seconds=cfg["seconds"], controller=controller, target=None,
                            world_config=WorldConfig(pushes=(push,))))
    return _finish(run.result, _StandCtl(run), t0, not run.result.fell,
                   {"series": _series(run.result)})


class _StandCtl:
    """Adapter giving :func:`run_metrics` the controller of a stand run."""

    def __init__(self, run) -> None:
        self.controller = run.controller
        self.control_dt = run.controller.control_dt

    def __getattr__(self, name: str):
        return getattr(self.controller, name)


SERIES_COLUMNS = ("t", "y1", "y2", "y3", "V", "tau_sq", "right_sole", "left_sole",
                  "output_error", "push")


def _series(result) -> dict[str, list]:
    """Time series kept in the result store for the report's figures (every 2nd step)."""
    a = result.recorder.arrays()
    return {k: np.asarray(a[k])[::2].tolist() for k in SERIES_COLUMNS if k in a}


SCENARIOS: dict[str, Scenario] = {
    "stand": Scenario("stand", draw_none, run_stand),
    "noise": Scenario("noise", draw_noise, run_noise),
    "push": Scenario("push", draw_push, run_push),
    "terrain": Scenario("terrain", draw_terrain, run_terrain),
    "model_error": Scenario("model_error", draw_model_error, run_model_error),
    "high_com": Scenario("high_com", draw_high_com, run_high_com),
    "stand_push": Scenario("stand_push", draw_none, run_stand_push),
}


def scenario_config(name: str, overrides: dict | None = None) -> dict:
    """The scenario's configuration: its defaults updated by ``overrides``."""
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; choose one of {sorted(SCENARIOS)}")
    cfg = dict(DEFAULTS[name])
    unknown = set(overrides or {}) - set(cfg)
    if unknown:
        raise ValueError(f"unknown option(s) {sorted(unknown)} for scenario {name!r}")
    cfg.update(overrides or {})
    return cfg
