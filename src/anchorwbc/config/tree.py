"""The configuration tree: one typed, nested tree of every parameter of a run.

Sections (each a dataclass that owns its defaults; nothing else writes them):

==============  ============================================================================
``robot``       a built-in robot (``valkyrie``, ``talos``, ``g1``) or a robot spec's path
``world``       :class:`anchorwbc.world.WorldConfig`: rate, contact, terrain, pushes, masses
``gait``        :class:`anchorwbc.scenarios.walk.GaitParams`: the footstep plan's gait
``estimator``   :class:`anchorwbc.estimation.EstimatorConfig`: what the controller sees
``scenario``    the command's (or campaign scenario's) own options dataclass
``controllers`` ``{name: config}``: each *run* controller's own dataclass (its registered
                ``config_class``), with its rate, solver, μ, gains and task weights
==============  ============================================================================

A tree is resolved from *layers* (partial nested dicts) applied in order over the
dataclasses' defaults: the command's own defaults (e.g. the benchmark's 1 kHz control),
presets, ``--config FILE.yaml``, the legacy flags (``--kappa`` ...) and ``--set PATH=VALUE``.
Resolution validates before anything runs (:class:`ConfigError`, one line naming the path,
the value and what is allowed): unknown paths (with a close-match suggestion), wrong types
and out-of-range values (pydantic, from the dataclasses' annotations), NaN or inf anywhere,
options of a controller that is not being run, and a world rate that is not an integer
multiple of a control rate.

The tree is read when a run is built, never on the per-step path.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import yaml
from pydantic import TypeAdapter, ValidationError

SECTIONS = ("robot", "world", "gait", "estimator", "scenario", "controllers")
BUILTIN_ROBOTS = ("valkyrie", "talos", "g1")  # anchorwbc.robots.registry.BUILTIN_ROBOTS
RATE_TOLERANCE = 1e-9  # relative tolerance of "world rate = k × control rate"


class ConfigError(ValueError):
    """An invalid configuration: the message is one line naming the path and the problem."""


@dataclass(frozen=True)
class Layer:
    """A partial tree and where it came from (for error messages)."""

    source: str
    values: Mapping[str, Any]


@dataclass
class RunConfig:
    """A resolved, validated configuration tree (see the module docstring)."""

    scenario: Any
    controllers: dict[str, Any]
    robot: str = "valkyrie"
    world: Any = None
    gait: Any = None
    estimator: Any = None
    command: str = ""

    def __post_init__(self) -> None:
        from anchorwbc.estimation import EstimatorConfig  # noqa: PLC0415
        from anchorwbc.scenarios.walk import GaitParams  # noqa: PLC0415
        from anchorwbc.world import WorldConfig  # noqa: PLC0415

        self.world = WorldConfig() if self.world is None else self.world
        self.gait = GaitParams() if self.gait is None else self.gait
        self.estimator = EstimatorConfig() if self.estimator is None else self.estimator

    @property
    def controller_names(self) -> tuple[str, ...]:
        return tuple(self.controllers)

    def only_controller(self) -> tuple[str, Any]:
        """``(name, config)`` of the single controller of a stand/walk run."""
        if len(self.controllers) != 1:
            raise ConfigError(f"this run needs exactly one controller, the tree has "
                              f"{sorted(self.controllers) or 'none'}")
        return next(iter(self.controllers.items()))

    def for_controller(self, name: str) -> RunConfig:
        """The same tree with only controller ``name`` (one trial of a campaign)."""
        return dataclasses.replace(self, controllers={name: self.controllers[name]})

    def to_dict(self) -> dict[str, Any]:
        """The tree as plain JSON-ready data (lists, not tuples; no NaN), in section order."""
        return {
            "robot": self.robot,
            "world": dump(self.world),
            "gait": dump(self.gait),
            "estimator": dump(self.estimator),
            "scenario": dump(self.scenario),
            "controllers": {name: dump(cfg) for name, cfg in sorted(self.controllers.items())},
        }

    def to_yaml(self) -> str:
        """The tree as YAML: mappings in block style, lists of numbers inline."""
        return yaml.dump(self.to_dict(), Dumper=_TreeDumper, sort_keys=False,
                         allow_unicode=True)

    def digest(self) -> str:
        """Short hash of the tree (canonical JSON)."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:12]


class _TreeDumper(yaml.SafeDumper):
    """Block mappings; lists of scalars on one line (``solref: [0.005, 1.0]``)."""


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(not isinstance(v, dict | list) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_TreeDumper.add_representer(list, _represent_list)


# ------------------------------------------------------------------------------- data
_ADAPTERS: dict[type, TypeAdapter] = {}


def _adapter(cls: type) -> TypeAdapter:
    if cls not in _ADAPTERS:
        _ADAPTERS[cls] = TypeAdapter(cls)
    return _ADAPTERS[cls]


def dump(obj: Any) -> Any:
    """A section (dataclass) as JSON-ready data; non-finite floats become None."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return strict_json(_adapter(type(obj)).dump_python(obj, mode="json"))
    return strict_json(obj)


def strict_json(obj: Any) -> Any:
    """``obj`` with tuples as lists, NumPy scalars as Python numbers and NaN/inf as None, so
    that ``json.dumps(..., allow_nan=False)`` accepts it."""
    if isinstance(obj, Mapping):
        return {str(k): strict_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [strict_json(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, str | bytes):
        try:
            obj = obj.item()
        except (ValueError, TypeError):
            return strict_json(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def defaults_dict(cls: type) -> dict[str, Any]:
    """The default instance of a section dataclass as plain data (the schema's shape)."""
    return _adapter(cls).dump_python(cls(), mode="python")


# ------------------------------------------------------------------------------- schema
@dataclass(frozen=True)
class Schema:
    """What a command's tree holds: one dataclass per section, one per run controller."""

    command: str
    scenario: type
    controllers: dict[str, type]
    all_controllers: tuple[str, ...] = ()
    sections: dict[str, type] = field(default_factory=dict)

    def node(self, section: str) -> type | None:
        if section == "scenario":
            return self.scenario
        return self.sections.get(section)


def make_schema(command: str, scenario: type, controllers: Sequence[str]) -> Schema:
    """The schema of a command running ``controllers`` (registered names)."""
    from anchorwbc.controllers import config_class, controller_names  # noqa: PLC0415
    from anchorwbc.estimation import EstimatorConfig  # noqa: PLC0415
    from anchorwbc.scenarios.walk import GaitParams  # noqa: PLC0415
    from anchorwbc.world import WorldConfig  # noqa: PLC0415

    known = controller_names()
    for name in controllers:
        if name not in known:
            raise ConfigError(f"unknown controller {name!r}{_suggest(name, known)}; "
                              f"registered: {', '.join(known)}")
    if len(set(controllers)) != len(controllers):
        raise ConfigError(f"duplicate controllers in {list(controllers)}")
    return Schema(command, scenario, {n: config_class(n) for n in controllers}, tuple(known),
                  {"world": WorldConfig, "gait": GaitParams, "estimator": EstimatorConfig})


def _suggest(word: str, candidates: Sequence[str]) -> str:
    match = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


def _is_node(value: Any) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _check_paths(values: Mapping[str, Any], default: Any, prefix: str, source: str) -> None:
    """Raise :class:`ConfigError` for a key of ``values`` that is no field of ``default``
    (a dataclass instance), recursing into nested dataclass fields."""
    if not isinstance(values, Mapping):
        raise ConfigError(f"{prefix} = {_show(values)}: expected a mapping of options "
                          f"({source})")
    names = [f.name for f in dataclasses.fields(default)]
    for key, value in values.items():
        path = f"{prefix}.{key}"
        if key not in names:
            raise ConfigError(f"{path}: unknown option{_suggest(str(key), names)} ({source}); "
                              f"options of {prefix}: {', '.join(names)}")
        sub = getattr(default, key)
        if _is_node(sub):
            _check_paths(value, sub, path, source)


def check_layer(schema: Schema, layer: Layer) -> None:
    """Every path of ``layer`` must exist in ``schema`` (see :func:`_check_paths`)."""
    values = layer.values
    if not isinstance(values, Mapping):
        raise ConfigError(f"{layer.source}: expected a mapping of sections, got {_show(values)}")
    for key, value in values.items():
        if key not in SECTIONS:
            raise ConfigError(f"{key}: unknown section{_suggest(str(key), SECTIONS)} "
                              f"({layer.source}); sections: {', '.join(SECTIONS)}")
        if key == "robot":
            continue
        if key == "controllers":
            _check_controllers(schema, value, layer.source)
            continue
        _check_paths(value, schema.node(key)(), key, layer.source)


def _check_controllers(schema: Schema, values: Any, source: str) -> None:
    if not isinstance(values, Mapping):
        raise ConfigError(f"controllers = {_show(values)}: expected a mapping of controller "
                          f"names ({source})")
    running = ", ".join(schema.controllers) or "none"
    for name, sub in values.items():
        if name not in schema.controllers:
            if name in schema.all_controllers:
                raise ConfigError(f"controllers.{name}: options of controller {name!r}, which "
                                  f"is not being run (running: {running}) ({source})")
            raise ConfigError(f"controllers.{name}: unknown controller"
                              f"{_suggest(str(name), schema.all_controllers)} ({source}); "
                              f"registered: {', '.join(schema.all_controllers)}")
        _check_paths(sub, schema.controllers[name](), f"controllers.{name}", source)


# ------------------------------------------------------------------------------- merging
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


# ------------------------------------------------------------------------------- validation
def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _build(cls: type, values: Mapping[str, Any], prefix: str) -> Any:
    """Validate ``values`` into ``cls`` (types and ranges from its annotations)."""
    try:
        obj = _adapter(cls).validate_python(dict(values))
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in (prefix, *err["loc"]))
        value = err.get("input")
        msg = "must be a finite number" if _non_finite(value) else err["msg"].rstrip(".")
        raise ConfigError(f"{loc} = {_show(value)}: {msg}") from None
    _check_finite(dump_raw(obj), prefix)
    validate = getattr(obj, "validate", None)
    if callable(validate):
        try:
            validate()
        except ValueError as exc:
            raise ConfigError(f"{prefix}: {exc}") from None
    return obj


def _non_finite(value: Any) -> bool:
    """A float (or a string pydantic would read as one) that is NaN or infinite."""
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            return False
    return isinstance(value, float) and not math.isfinite(value)


def dump_raw(obj: Any) -> Any:
    return _adapter(type(obj)).dump_python(obj, mode="python")


def _check_finite(value: Any, path: str) -> None:
    """NaN or inf anywhere in a section is an error."""
    if isinstance(value, Mapping):
        for key, sub in value.items():
            _check_finite(sub, f"{path}.{key}")
    elif isinstance(value, list | tuple):
        for i, sub in enumerate(value):
            _check_finite(sub, f"{path}.{i}")
    elif isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{path} = {value}: must be a finite number")


def check_robot(value: Any) -> str:
    """``robot``: a built-in name, or the path of a robot spec (``.yaml``/``.yml``)."""
    if isinstance(value, str) and value.endswith((".yaml", ".yml")):
        return value
    if not isinstance(value, str) or value not in BUILTIN_ROBOTS:
        raise ConfigError(f"robot = {_show(value)}: unknown robot"
                          f"{_suggest(str(value), BUILTIN_ROBOTS)}; built-in robots: "
                          f"{', '.join(BUILTIN_ROBOTS)}, or the path of a robot spec (.yaml)")
    return value


def _check_duration(cfg: RunConfig) -> None:
    """A run lasts at least one control period of every controller."""
    seconds = getattr(cfg.scenario, "seconds", None)
    if seconds is None:
        return
    for name, ccfg in cfg.controllers.items():
        period = 1.0 / float(getattr(ccfg, "control_rate", math.inf))
        if seconds < period * (1.0 - RATE_TOLERANCE):
            raise ConfigError(f"scenario.seconds = {seconds:g}: shorter than one control "
                              f"period of controllers.{name} ({period:g} s)")


def _check_robot_names(cfg: RunConfig) -> None:
    """Bodies named in the world section (pushes, mass changes) exist on the robot
    (``torso`` names the robot's torso body)."""
    from anchorwbc.robots import load_robot  # noqa: PLC0415

    robot = load_robot(cfg.robot)
    links = robot.link_masses
    named = [(f"world.pushes.{i}.body", p.body) for i, p in enumerate(cfg.world.pushes)
             if p.body != "torso"]
    named += [(f"world.link_masses.{name}", name) for name in cfg.world.link_masses]
    for path, name in named:
        if name not in links:
            raise ConfigError(f"{path} = {name!r}: no such link of {cfg.robot}"
                              f"{_suggest(name, list(links))}")


def _check_rates(cfg: RunConfig) -> None:
    """The world steps an integer number of times per control period (zero-order hold)."""
    world_rate = float(cfg.world.rate)
    for name, ccfg in cfg.controllers.items():
        rate = getattr(ccfg, "control_rate", None)
        if rate is None:
            continue
        ratio = world_rate / float(rate)
        if ratio < 1.0 - RATE_TOLERANCE or abs(ratio - round(ratio)) > RATE_TOLERANCE * ratio:
            multiples = ", ".join(f"{world_rate / k:g}" for k in range(1, 6)
                                  if world_rate / k >= 1.0)
            raise ConfigError(f"controllers.{name}.control_rate = {rate:g}: world.rate = "
                              f"{world_rate:g} Hz must be an integer multiple of it (e.g. "
                              f"{multiples} Hz)")


def resolve(schema: Schema, layers: Sequence[Layer]) -> RunConfig:
    """Apply ``layers`` over the schema's defaults, validate, and build the tree.

    Raises:
        ConfigError: the first problem found (see the module docstring).
    """
    tree: dict[str, Any] = {}
    for layer in layers:
        check_layer(schema, layer)
        tree = merge(tree, layer.values)
    robot = check_robot(tree.get("robot", RunConfig.robot))
    sections = {name: _build(cls, tree.get(name, {}), name)
                for name, cls in schema.sections.items()}
    scenario = _build(schema.scenario, tree.get("scenario", {}), "scenario")
    given = tree.get("controllers", {})
    controllers = {name: _build(cls, given.get(name, {}), f"controllers.{name}")
                   for name, cls in schema.controllers.items()}
    cfg = RunConfig(scenario=scenario, controllers=controllers, robot=robot,
                    command=schema.command, **sections)
    _check_rates(cfg)
    _check_duration(cfg)
    _check_robot_names(cfg)
    return cfg


def from_dict(schema: Schema, data: Mapping[str, Any]) -> RunConfig:
    """Rebuild a tree from :meth:`RunConfig.to_dict` output (e.g. in a campaign worker)."""
    return resolve(schema, [Layer("stored tree", data)])
