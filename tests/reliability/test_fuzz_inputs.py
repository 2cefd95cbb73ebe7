"""Fuzzed input surfaces (Hypothesis, fixed seed): ``--set`` strings, configuration files and
footstep plans either work (exit 0) or exit 2 with one line, never a traceback, and a
rejected run leaves no output directory."""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from anchorwbc.cli import main

FUZZ = settings(max_examples=200, derandomize=True, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])

PATHS = ["world.friction", "world.rate", "world.pushes", "world.link_masses", "gait.n_steps",
         "gait.step_length", "scenario.seconds", "scenario.plan_file", "robot", "estimator.kind",
         "estimator.sigma_p", "controllers.proposed.kappa", "controllers.proposed.solver",
         "controllers.proposed.weights.swing.kp", "controllers.proposed.weights",
         "controllers.standard.kp", "controllers", "world", "kappa", "world.solref"]
VALUES = st.one_of(
    st.sampled_from(["nan", ".inf", "-1", "0", "1e400", "abc", "[", "[1, 2]", "{a: 1}", "",
                     "true", "null", "[0.1, 0.2, 0.3]", "2000", "300", "daqp", "noisy"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=12))


def _run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, err.getvalue()


def _assert_clean(code: int, err: str) -> None:
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err
    if code == 2:
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("anchorwbc: error: "), err


@FUZZ
@given(path=st.one_of(st.sampled_from(PATHS), st.text(max_size=20)), value=VALUES)
def test_set_strings(path: str, value: str) -> None:
    _assert_clean(*_run(["config", "show", "walk", "--set", f"{path}={value}"]))


@settings(max_examples=100, derandomize=True, deadline=None)
@given(text=st.one_of(
    st.text(max_size=80),
    st.dictionaries(st.sampled_from(["world", "gait", "controllers", "scenario", "robot", "x"]),
                    st.one_of(st.integers(), st.text(max_size=5), st.none(),
                              st.dictionaries(st.sampled_from(["rate", "friction", "kp",
                                                               "proposed", "seconds"]),
                                              st.one_of(st.floats(), st.integers(),
                                                        st.text(max_size=4)), max_size=3)),
                    max_size=3).map(json.dumps)))
def test_config_files(text: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.yaml"
        path.write_text(text, encoding="utf-8")
        _assert_clean(*_run(["config", "show", "walk", "--config", str(path)]))


NUMBER = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32),
                   st.integers(-5, 30), st.text(max_size=3), st.booleans(), st.none())
POSE = st.one_of(st.fixed_dictionaries({"position": st.lists(NUMBER, max_size=4),
                                        "yaw": NUMBER}),
                 st.fixed_dictionaries({"position": st.just([0.0, 0.138, 0.0])}),
                 NUMBER, st.lists(NUMBER, max_size=3))
STEP = st.one_of(st.fixed_dictionaries({"side": st.sampled_from(["left", "right", "mid", 3]),
                                        "t_liftoff": NUMBER, "t_touchdown": NUMBER,
                                        "position": st.lists(NUMBER, max_size=4)}), NUMBER)
PLAN = st.one_of(
    st.fixed_dictionaries({"initial": st.one_of(
        st.fixed_dictionaries({"left": POSE, "right": POSE}), NUMBER),
        "steps": st.one_of(st.lists(STEP, max_size=3), NUMBER), "t_end": NUMBER}),
    st.lists(NUMBER, max_size=3), NUMBER)


@FUZZ
@given(plan=PLAN)
def test_footstep_plans(plan) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path, out = Path(tmp) / "plan.json", Path(tmp) / "out"
        path.write_text(json.dumps(plan), encoding="utf-8")
        code, err = _run(["walk", "--plan", str(path), "--seconds", "0.02", "--no-progress",
                          "--out", str(out)])
        _assert_clean(code, err)
        if code == 2:
            assert not out.exists()
