"""The per-step log: stacked columns, .npz round trip with meta, bounded memory by
thinning to evenly spaced rows, and rows only counted once complete."""

from __future__ import annotations

import numpy as np
import pytest

from anchorwbc.recorder import Recorder, load_log, max_ignoring_nan


def _row(i: int) -> dict:
    return {"t": 0.005 * i, "vec": np.array([i, 2.0 * i, -i]), "flag": i % 2,
            "tau": np.full(30, float(i)), "const": 2.5, "index": i}


def test_columns_stack_with_their_shapes():
    rec = Recorder()
    n = 2500  # beyond the first allocation, so the buffers grow
    for i in range(n):
        rec.append(**_row(i))
    a = rec.arrays()
    assert len(rec) == n and rec.stride == 1
    assert a["t"].shape == (n,) and a["vec"].shape == (n, 3) and a["tau"].shape == (n, 30)
    assert a["flag"].dtype == np.int64 and a["t"].dtype == np.float64
    i = np.arange(n)
    np.testing.assert_array_equal(a["index"], i)
    np.testing.assert_array_equal(a["vec"], np.stack([i, 2.0 * i, -i], axis=1))
    np.testing.assert_array_equal(a["tau"][:, 7], i)
    a["t"][:] = -1.0  # copies: the log is unchanged
    assert rec.arrays()["t"][1] == 0.005


def test_save_load_round_trip_with_meta(tmp_path):
    rec = Recorder()
    for i in range(10):
        rec.append(**_row(i))
    rec.meta.update(alpha=1.5e-3, controller="proposed", beta=0.25)
    path = rec.save(tmp_path / "sub" / "log.npz")
    cols, meta = load_log(path)
    assert set(cols) == set(rec.arrays())
    for k, v in rec.arrays().items():
        np.testing.assert_array_equal(cols[k], v)
        assert cols[k].dtype == v.dtype
    assert meta == {"alpha": 1.5e-3, "controller": "proposed", "beta": 0.25, "log_stride": 1}


@pytest.mark.parametrize(("max_rows", "n"), [
    (8, 64), (8, 96), (10, 1000), (2, 32), (7, 77), (3, 16),  # odd max_rows too
])
def test_thinning_keeps_evenly_spaced_rows(tmp_path, max_rows, n):
    rec = Recorder(max_rows=max_rows)
    for i in range(n):
        rec.append(**_row(i))
    a = rec.arrays()
    s = rec.stride
    assert s & (s - 1) == 0 and s > 1  # a power of two
    assert len(rec) <= max_rows
    # every stride-th appended row, from the first, and the coarsest stride needed only
    np.testing.assert_array_equal(a["index"], np.arange(0, n, s))
    assert len(np.arange(0, n, s // 2)) > max_rows
    # vector columns are thinned with the same rows
    np.testing.assert_array_equal(a["vec"][:, 1], 2.0 * a["index"])
    np.testing.assert_array_equal(a["tau"][:, 0], a["index"])
    if n % s == 0:  # a constant integrates exactly: Σ c · stride = c · n
        assert a["const"].sum() * s == 2.5 * n
    _, meta = load_log(rec.save(tmp_path / "log.npz"))
    assert meta["log_stride"] == s


def test_short_run_is_not_thinned():
    rec = Recorder(max_rows=16)
    for i in range(16):
        rec.append(**_row(i))
    assert rec.stride == 1 and len(rec) == 16
    rec.append(**_row(16))
    assert rec.stride == 2
    np.testing.assert_array_equal(rec.arrays()["index"], np.arange(0, 17, 2))


class _Interrupt:
    """A value whose conversion is interrupted (like Ctrl-C during the append)."""

    def __float__(self):
        raise KeyboardInterrupt


def test_interrupted_append_is_not_counted():
    rec = Recorder()
    rec.append(**_row(0))
    rec.append(**_row(1))
    bad = {**_row(2), "const": _Interrupt()}  # "t", "vec", "flag", "tau" written before it
    with pytest.raises(KeyboardInterrupt):
        rec.append(**bad)
    assert len(rec) == 2
    np.testing.assert_array_equal(rec.arrays()["index"], [0, 1])
    with pytest.raises(ValueError):  # a malformed row is not counted either
        rec.append(**{**_row(3), "vec": np.zeros(2)})
    assert len(rec) == 2
    rec.append(**_row(4))
    a = rec.arrays()
    np.testing.assert_array_equal(a["index"], [0, 1, 4])
    np.testing.assert_array_equal(a["vec"][2], [4.0, 8.0, -4.0])


def test_max_rows_must_allow_thinning():
    with pytest.raises(ValueError, match="max_rows"):
        Recorder(max_rows=1)


def test_max_ignoring_nan():
    assert max_ignoring_nan(np.array([np.nan, 1.0, 3.0, np.nan])) == 3.0
    assert max_ignoring_nan(np.full(4, np.nan)) is None
    assert max_ignoring_nan(np.array([])) is None
