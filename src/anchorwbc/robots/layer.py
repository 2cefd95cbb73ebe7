"""A robot's defaults as a layer of the configuration tree.

:func:`robot_layer` is applied after the command's own defaults and before the user's
layers (presets, ``--config``, flags, ``--set``), so anything the user sets wins.  It holds:

* ``gait``: the robot's gait fields (step length, width, CoM height, apex ...);
* ``scenario.target`` of ``stand`` (and of ``campaign stand``): the robot's stand target;
* for every run controller with interface gains κ, K_D (the proposed one), those gains
  scaled by r = m / m_ref (rule ``mass``, :mod:`anchorwbc.robots.robot`);
* for every run controller with task weights, the robot's ``task_weights`` (the same for
  every controller);
* the campaign push magnitudes scaled by r: ``push``'s ``force_range`` (the paper's
  400-600 N) and ``stand_push``'s ``force`` (800 N), i.e. the same impulse per kilogram.

Valkyrie's layer changes nothing (its defaults are the dataclasses' defaults, r = 1).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from anchorwbc.config.tree import Layer, merge
from anchorwbc.robots.robot import Robot

#: The campaign scenarios' push forces [N] scaled by the rule, and their options' fields.
PUSH_FIELDS = {"push": ("force_range", (400.0, 600.0)), "stand_push": ("force", 800.0)}


def _fields(cls: type) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


def _scaled(value: Any, ratio: float) -> Any:
    if isinstance(value, tuple | list):
        return [float(v) * ratio for v in value]
    return float(value) * ratio


def controller_layer(robot: Robot, controllers: Sequence[str]) -> dict[str, Any]:
    """``controllers.<name>`` entries of the robot's layer (gains by the rule, weights)."""
    from anchorwbc.controllers import config_class  # noqa: PLC0415

    ratio = robot.mass_ratio
    out: dict[str, Any] = {}
    for name in controllers:
        cls = config_class(name)
        fields, entry = _fields(cls), {}
        if ratio != 1.0 and {"kappa", "kd"} <= fields:
            default = cls()
            entry.update(kappa=default.kappa * ratio, kd=default.kd * ratio)
        if robot.defaults.task_weights and "weights" in fields:
            entry["weights"] = dict(robot.defaults.task_weights)
        if entry:
            out[name] = entry
    return out


def scenario_layer(robot: Robot, command: str, scenario: str | None) -> dict[str, Any]:
    """``scenario`` entries of the robot's layer (stand target, scaled pushes)."""
    if command == "stand" or (command == "campaign" and scenario == "stand"):
        return {"target": list(robot.defaults.stand_target)}
    ratio = robot.mass_ratio
    if command == "campaign" and scenario in PUSH_FIELDS and ratio != 1.0:
        field, value = PUSH_FIELDS[scenario]
        return {field: _scaled(value, ratio)}
    return {}


def robot_layer(robot: Robot, command: str, controllers: Sequence[str],
                scenario: str | None = None) -> Layer:
    """The robot's defaults for ``command`` (and campaign ``scenario``) as a tree layer."""
    values: dict[str, Any] = {}
    if robot.defaults.gait:
        values["gait"] = dict(robot.defaults.gait)
    if command != "reproduce":
        scen = scenario_layer(robot, command, scenario)
        if scen:
            values["scenario"] = scen
    ctrl = controller_layer(robot, controllers)
    if ctrl:
        values = merge(values, {"controllers": ctrl})
    return Layer(f"robot {robot.name} defaults", values)
