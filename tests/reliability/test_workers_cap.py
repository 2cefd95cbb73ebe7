"""Item 6 (part): ``--workers`` is capped at the usable CPUs, with a one-line note."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from anchorwbc.cli import main
from anchorwbc.experiments.runner import cap_workers, usable_cpus


def test_cap_workers_at_the_affinity_mask() -> None:
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert usable_cpus() == cpus
    assert cap_workers(1000) == (cpus, f"--workers 1000 capped at {cpus}, the number of "
                                       "usable CPUs")
    assert cap_workers(cpus) == (cpus, None)
    assert cap_workers(0) == (0, None)  # rejected later with its own message
    assert cap_workers(1000, backend="ray") == (1000, None)  # tasks in flight on a cluster


def test_campaign_notes_the_cap(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "notes.txt"
    bad.write_text("not a store\n")
    assert main(["campaign", "push", "--trials", "1", "--workers", "1000", "--db", str(bad),
                 "--no-progress"]) == 2  # stops at the store check: nothing started
    err = capsys.readouterr().err.splitlines()
    assert err[0] == f"anchorwbc: note: --workers 1000 capped at {usable_cpus()}, the number " \
                     "of usable CPUs"
    assert len(err) == 2 and err[1].startswith("anchorwbc: error: ")
