"""Item 1: workers (and the multiprocessing resource tracker) die with their parent."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest
from reliability_helpers import (
    DUMMY_CAMPAIGN,
    SHORT_PUSH,
    count_rows,
    descendants,
    kill_and_reap,
    start_cli,
    start_script,
    wait_gone,
    wait_until,
)

ORPHAN_GRACE_S = 5.0  # the bound: no child alive 5 s after the parent died


def _kill_parent_and_check(proc, min_children: int) -> None:
    children = descendants(proc.pid)
    assert len(children) >= min_children, children
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()  # not communicate(): surviving orphans would hold its pipes open
    left = wait_gone(children, ORPHAN_GRACE_S)
    orphans = [(p.pid, " ".join(p.cmdline())[-60:]) for p in left]
    kill_and_reap(left)
    assert not orphans, orphans


def test_kill_9_of_campaign_parent_leaves_no_child(tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    proc = start_cli("campaign", "push", "--trials", "12", "--workers", "2", "--db", str(db),
                     "--no-progress", *SHORT_PUSH)
    try:
        # 2 workers + the resource tracker, with trials under way
        wait_until(lambda: count_rows(db) >= 1 and len(descendants(proc.pid)) >= 3, 120,
                   "the first recorded trial", proc)
        _kill_parent_and_check(proc, min_children=3)
    finally:
        if proc.poll() is None:
            proc.kill()


@pytest.mark.parametrize("pdeathsig", [True, False], ids=["pdeathsig", "watchdog-only"])
def test_workers_follow_their_parent_with_and_without_the_signal(
    tmp_path: Path, pdeathsig: bool
) -> None:
    script = tmp_path / "campaign.py"
    script.write_text(DUMMY_CAMPAIGN)
    db = tmp_path / "r.sqlite"
    env = {"NO_PDEATHSIG": "0" if pdeathsig else "1"}
    proc = start_script(script, str(db), "1.0", "2", env=env)
    try:
        wait_until(lambda: count_rows(db, "claims") >= 2 and len(descendants(proc.pid)) >= 3,
                   60, "two claimed trials", proc)
        _kill_parent_and_check(proc, min_children=3)
    finally:
        if proc.poll() is None:
            proc.kill()
