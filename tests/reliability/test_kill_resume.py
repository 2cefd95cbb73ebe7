"""The standing guarantee: kill -9 three times at random moments during
``campaign push --trials 12 --workers 2``, then a resume, gives 12 rows per controller equal
to an uninterrupted run (success, fall time and every metric but the timing columns)."""

from __future__ import annotations

import os
import random
import signal
import time
from pathlib import Path

import pytest
from reliability_helpers import (
    cli,
    count_rows,
    descendants,
    kill_and_reap,
    start_cli,
    trial_rows,
    wait_gone,
    wait_until,
)

TRIALS = 12
KILLS = 3
ARGS = ("campaign", "push", "--trials", str(TRIALS), "--workers", "2", "--no-progress")


@pytest.mark.slow
def test_three_kill_9_then_resume_equals_an_uninterrupted_run(tmp_path: Path) -> None:
    rng = random.Random(20211)
    killed_db = tmp_path / "killed.sqlite"
    targets = sorted(rng.sample(range(1, 2 * TRIALS - 2), KILLS))
    recorded_at_kill = []
    for target in targets:
        proc = start_cli(*ARGS, "--db", str(killed_db))
        try:
            wait_until(lambda t=target: count_rows(killed_db) >= t, 600, f"{target} rows", proc)
            time.sleep(rng.uniform(0.0, 1.0))  # a random moment, trials in flight
            children = descendants(proc.pid)
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
        finally:
            if proc.poll() is None:
                proc.kill()
        left = wait_gone(children, 5.0)
        kill_and_reap(left)
        assert not left, "orphans after kill -9"
        recorded_at_kill.append(count_rows(killed_db))
    assert recorded_at_kill[-1] < 2 * TRIALS, recorded_at_kill  # the kills cut the campaign
    resumed = cli(*ARGS, "--db", str(killed_db), timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    reference_db = tmp_path / "reference.sqlite"
    reference = cli(*ARGS, "--db", str(reference_db), timeout=600)
    assert reference.returncode == 0, reference.stderr
    rows, expected = trial_rows(killed_db), trial_rows(reference_db)
    assert len(rows) == 2 * TRIALS and rows == expected
    assert all(row["error"] is None for row in rows.values())
    print(f"rows recorded at each kill: {recorded_at_kill}")
