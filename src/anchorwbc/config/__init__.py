"""One configuration tree for every command and campaign (see :mod:`.tree`).

Build one in Python::

    from anchorwbc.config import Layer, resolve_command
    cfg = resolve_command("walk", ["proposed"], [
        Layer("mine", {"controllers": {"proposed": {"kappa": 2500.0}},
                       "world": {"friction": 0.4}})])

or from the command line with ``--config FILE.yaml`` and ``--set PATH=VALUE``;
``anchorwbc config show COMMAND`` prints the resolved tree.
"""

from anchorwbc.config.commands import (
    COMMANDS,
    NoOptions,
    command_defaults,
    gait_preset_layer,
    parse_presets,
    preset_layer,
    preset_names,
    resolve_command,
    scenario_class,
    schema_for,
    tree_from_dict,
)
from anchorwbc.config.tree import (
    SECTIONS,
    ConfigError,
    Layer,
    RunConfig,
    Schema,
    dump,
    load_config_file,
    make_schema,
    parse_set,
    resolve,
    sets_layer,
    strict_json,
)

__all__ = ["COMMANDS", "SECTIONS", "ConfigError", "Layer", "NoOptions", "RunConfig", "Schema",
           "command_defaults", "dump", "gait_preset_layer", "load_config_file", "make_schema",
           "parse_presets", "parse_set", "preset_layer", "preset_names", "resolve",
           "resolve_command", "scenario_class", "schema_for", "sets_layer", "strict_json",
           "tree_from_dict"]
