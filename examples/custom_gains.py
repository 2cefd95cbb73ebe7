"""A configuration tree built in Python: the standard baseline with stiffer CoM gains on a
more slippery floor, walked, and its summary printed.

    python examples/custom_gains.py [--seconds 6]

The same run from the command line:

    anchorwbc walk --controller standard --set controllers.standard.kp=400 \\
        --set controllers.standard.kv=40 --set world.friction=0.5 --seconds 6
"""

from __future__ import annotations

import argparse
import json

from anchorwbc.config import Layer, resolve_command
from anchorwbc.scenarios.walk import run_walk


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=6.0, help="simulated time [s]")
    args = parser.parse_args()
    mine = Layer("custom_gains.py", {
        "controllers": {"standard": {"kp": 400.0, "kv": 40.0}},
        "world": {"friction": 0.5},
        "scenario": {"seconds": args.seconds},
    })
    tree = resolve_command("walk", ["standard"], [mine])  # validated like --set
    run = run_walk(tree)
    print(json.dumps({k: run.summary[k] for k in
                      ("fell", "steps_completed", "steps_planned", "max_com_error_m",
                       "energy_tau2")}, indent=2))
    print("kp in the recorded tree:", tree.to_dict()["controllers"]["standard"]["kp"])


if __name__ == "__main__":
    main()
