"""``anchorwbc bench``: a short run gives finite, positive figures in the documented JSON
shape (no timing assertions), and the TSID peer (skipped when tsid is not installed) uses a
pinocchio model equal to ours and solves QPs that satisfy its own dynamics."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from anchorwbc import bench
from anchorwbc.cli import main
from anchorwbc.peers import PeerUnavailable, tsid_peer

PHASE_KEYS = ("step_us", "solve_us", "model_us", "assembly_us", "world_step_us", "glue_us")
PCT = ("median", "p90", "p99")


def _finite_positive(p: dict) -> bool:
    return all(math.isfinite(p[k]) and p[k] > 0.0 for k in PCT)


@pytest.fixture(scope="module")
def short_result() -> dict:
    return bench.run_bench(bench.bench_tree(seconds=0.3, warmup=0.05), noise=3,
                           profile_steps=30, kernels=False)


def test_short_bench_has_documented_shape(short_result):
    result = json.loads(json.dumps(short_result))  # JSON-serialisable
    assert set(result) >= {"machine", "versions", "controllers"}
    assert "peer" not in result
    assert result["machine"]["cpu"] and result["machine"]["logical_cores"] >= 1
    for pkg in ("numpy", "scipy", "mujoco", "daqp", "proxsuite", "anchorwbc"):
        assert result["versions"][pkg]
    assert set(result["controllers"]) == {"proposed", "standard"}
    for entry in result["controllers"].values():
        for key in PHASE_KEYS:
            assert set(entry[key]) >= set(PCT)
            assert _finite_positive(entry[key]), key
            assert entry[key]["median"] <= entry[key]["p90"] <= entry[key]["p99"]
        rtf = entry["realtime_factor_1khz"]
        assert math.isfinite(rtf) and rtf > 0.0
        assert entry["steps"] == 300 and not entry["fell"]
        assert 0.0 < entry["glue_fraction"] < 1.0
        counts = entry["warm_start"]  # every solve of the run, warm-up included
        assert set(counts) == {"warm_hits", "corrected", "cold_solves", "skipped", "refined"}
        assert counts["warm_hits"] + counts["corrected"] + counts["cold_solves"] >= entry["steps"]
        assert counts["cold_solves"] >= 1 and counts["skipped"] <= counts["cold_solves"]
        assert counts["refined"] <= counts["warm_hits"] + counts["corrected"]
        assert 0.0 < entry["compiled_share"]["share"] < 1.0
    noisy = result["noisy"]  # the same controllers under Table I's level-3 noise
    assert noisy["level"] == 3 and noisy["sigmas_mm_deg_mm_s"] == list(bench.NOISE_LEVELS[3])
    assert set(noisy["controllers"]) == {"proposed", "standard"}
    for entry in noisy["controllers"].values():
        assert _finite_positive(entry["step_us"]) and not entry["fell"]
    targets = result["targets"]
    assert "proposed:noisy_over_clean_step_median" in targets
    for t in targets.values():
        assert isinstance(t["met"], bool) and math.isfinite(t["value"])


def test_noisy_tree_uses_table_one():
    tree = bench.noisy_tree(bench.bench_tree(seconds=0.1), 2)
    sp, sr, sv = bench.NOISE_LEVELS[2]
    est = tree.estimator
    assert est.kind == "noisy" and est.sigma_p == sp * 1e-3 and est.sigma_v == sv * 1e-3
    assert est.sigma_r == pytest.approx(np.deg2rad(sr), rel=1e-15)
    with pytest.raises(ValueError):
        bench.noisy_tree(tree, len(bench.NOISE_LEVELS))


def test_kernel_timing_shape(monkeypatch):
    """The plumbing of the JIT / cached-load measurement (the real probe compiles every
    kernel in a fresh cache, seconds: run by ``anchorwbc bench``, not here)."""
    monkeypatch.setattr(bench, "_KERNEL_PROBE", "import json; print(json.dumps("
                        "{'import_s': 0.1, 'warmup_s': 0.2, 'enabled': True}))")
    out = bench.kernel_timing()
    assert out == {"jit_first_run_s": 0.2, "cached_load_s": 0.2, "import_s": 0.1,
                   "enabled": True}


def test_cli_peer_placo_explains(capsys):
    assert main(["bench", "--peer", "placo", "--seconds", "0.05", "--warmup", "0"]) == 2
    assert "numpy" in capsys.readouterr().err


def test_report_lists_every_phase(short_result):
    text = bench.format_report(short_result)
    for label in ("model terms", "QP assembly/update", "QP solve", "whole control step",
                  "world step", "Python glue", "real-time factor", "machine:", "versions:"):
        assert label in text


def test_cli_writes_json(tmp_path, capsys):
    path = tmp_path / "bench.json"
    code = main(["bench", "--seconds", "0.05", "--warmup", "0", "--controllers", "standard",
                 "--json", str(path)])
    assert code == 0
    data = json.loads(path.read_text())
    assert list(data["controllers"]) == ["standard"]
    assert _finite_positive(data["controllers"]["standard"]["step_us"])
    assert "whole control step" in capsys.readouterr().out


def test_cli_peer_message_without_tsid(monkeypatch, capsys):
    def missing() -> None:
        raise PeerUnavailable(tsid_peer.INSTALL_HINT)

    monkeypatch.setattr(tsid_peer, "require", missing)
    code = main(["bench", "--peer", "tsid", "--seconds", "0.05", "--warmup", "0"])
    assert code == 2
    assert "pip install -e .[peers]" in capsys.readouterr().err


def test_unknown_controller_is_an_error(capsys):
    assert main(["bench", "--controllers", "nope", "--seconds", "0.01", "--warmup", "0"]) == 2


# -- TSID peer (optional) ---------------------------------------------------------------------
needs_tsid = pytest.mark.skipif(not tsid_peer.available(), reason="tsid/pinocchio not installed")


@needs_tsid
def test_pinocchio_model_matches_ours(model):
    eq = tsid_peer.check_equivalence(model, n_states=6, seed=3)
    assert eq["mass_rel"] < 1e-9
    assert eq["kinetic_energy_rel"] < 1e-8
    assert eq["mass_matrix_rel"] < 1e-8  # armature included on both sides
    assert eq["bias_rel"] < 1e-8
    assert eq["com_abs_m"] < 1e-9 and eq["frame_pos_abs_m"] < 1e-9


@needs_tsid
def test_tsid_standing_solution_satisfies_dynamics(robot, model):
    from anchorwbc.controllers import ControlReference, make_controller
    from anchorwbc.model import NominalModel

    peer = tsid_peer.TsidStandardPeer(NominalModel(robot))
    q, v = model.q_nominal.copy(), np.zeros(model.nv)
    model.update(q, v)
    ref = ControlReference(p_lip=model.com + np.array([0.01, 0.02, -0.01]), v_lip=np.zeros(3),
                           a_lip=np.zeros(3))
    out = peer.step(q, v, 0.0, ref)
    assert out.ok
    assert set(out.forces) == {"left", "right"}
    assert peer.own_dynamics_residual() < 1e-9
    assert tsid_peer.nominal_dynamics_residual(model, q, v, out) < 1e-9
    # the same standing QP as our standard controller (without the τ regularisation, which
    # TSID's Python API cannot represent): the torques agree closely
    ours = make_controller("standard", NominalModel(robot))
    ours.config = replace(ours.config, weights=replace(ours.config.weights, reg_tau=0.0))
    ours.reset(q, v, 0.0)
    tau = ours.step(q, v, 0.0, ref).tau
    assert np.abs(tau - out.tau).max() < 0.01 * np.abs(tau).max()


@needs_tsid
def test_peer_bench_shape():
    result = bench.run_bench(bench.bench_tree(("standard",), seconds=0.1, warmup=0.0),
                             peer="tsid")
    peer = json.loads(json.dumps(result))["peer"]["tsid"]
    assert _finite_positive(peer["step_us"])
    assert math.isfinite(peer["ratio_standard_over_tsid"]) and peer["ratio_standard_over_tsid"] > 0
    assert peer["states"] == 100 and peer["qp_failures"] == 0
    assert peer["agreement"]["dynamics_residual_own_rel"] < 1e-9
    assert peer["agreement"]["dynamics_residual_nominal_rel"] < 1e-9
    # walking double support: TSID and our standard QP give the same torques
    assert peer["agreement"]["tau_max_abs_diff_nm"]["double_support"]["median"] < 0.05
    blocked = peer["blocked"]  # the same states again, in alternating runs
    assert _finite_positive(blocked["ours_step_us"]) and _finite_positive(blocked["tsid_step_us"])
    assert blocked["ratio_standard_over_tsid"] > 0
    text = bench.format_report(result)
    assert "TSID peer" in text and "blocked replay" in text
