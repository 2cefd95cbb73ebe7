"""Layers of the tree from text: ``--set PATH=VALUE`` items, ``--config FILE.yaml``, and the
deep merge that applies them in order."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import yaml

from anchorwbc.config.run_config import SECTIONS, ConfigError, Layer


def merge(base: dict[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """Deep merge of ``values`` into a copy of ``base`` (mappings merge, the rest replaces)."""
    out = dict(base)
    for key, value in values.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(dict(out[key]), value)
        else:
            out[key] = value
    return out



def set_path(tree: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """A nested dict with ``value`` at the dotted ``path`` merged into ``tree``."""
    keys = path.split(".")
    nested: Any = value
    for key in reversed(keys):
        nested = {key: nested}
    return merge(tree, nested)



def parse_set(item: str) -> tuple[str, Any]:
    """``"a.b=VALUE"`` -> ``("a.b", value)``; the value is parsed as a YAML scalar or list
    (``400`` -> 400, ``[700, 900]`` -> [700, 900], ``pelvis`` -> "pelvis")."""
    path, sep, raw = item.partition("=")
    path = path.strip()
    if not sep or not path:
        raise ConfigError(f"--set {item!r}: expected PATH=VALUE, e.g. world.friction=0.4")
    if any(not part for part in path.split(".")):
        raise ConfigError(f"--set {item!r}: {path!r} is not a dotted path")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        first = str(exc).strip().splitlines()[0]
        raise ConfigError(f"--set {item!r}: the value is not valid YAML ({first})") from None
    return path, value



def sets_layer(items: Sequence[str], bare_section: str | None = None,
               source: str = "--set") -> Layer:
    """A layer from ``--set`` items.  With ``bare_section``, a path whose first part is not a
    section is read inside that section (``force_range=...`` = ``scenario.force_range``)."""
    tree: dict[str, Any] = {}
    for item in items:
        path, value = parse_set(item)
        if bare_section and path.split(".")[0] not in SECTIONS:
            path = f"{bare_section}.{path}"
        tree = set_path(tree, path, value)
    return Layer(source, tree)



def load_config_file(path: str) -> Layer:
    """A layer from a YAML file (a partial tree)."""
    try:
        with open(path, encoding="utf-8") as fh:
            values = yaml.safe_load(fh)
    except FileNotFoundError:
        raise ConfigError(f"--config {path}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"--config {path}: is a directory, not a YAML file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"--config {path}: cannot read ({exc})") from None
    except yaml.YAMLError as exc:
        first = str(exc).strip().splitlines()[0]
        raise ConfigError(f"--config {path}: not valid YAML ({first})") from None
    if values is None:
        values = {}
    if not isinstance(values, Mapping):
        raise ConfigError(f"--config {path}: expected a mapping of sections "
                          f"({', '.join(SECTIONS)}), got {type(values).__name__}")
    return Layer(f"--config {path}", values)
