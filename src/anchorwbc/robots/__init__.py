"""Robot descriptions and their MuJoCo models; built-in robots by name."""

from __future__ import annotations

from anchorwbc.robots.description import RobotDescription, valkyrie

BUILTIN = {"valkyrie": valkyrie}


def robot_description(name: str) -> RobotDescription:
    """The description of built-in robot ``name`` (section ``robot`` of the tree)."""
    if name not in BUILTIN:
        raise ValueError(f"unknown robot {name!r}; built-in robots: {', '.join(BUILTIN)}")
    return BUILTIN[name]()
