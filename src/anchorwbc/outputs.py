"""Output targets checked before any work: directories, files, and "another run's" outputs.

A command that writes results (``stand``/``walk --out``, ``--video``, ``bench --json``)
checks its targets *before* it simulates, so a mistake costs nothing and leaves nothing
behind: nothing is created here, and writability is probed with a temporary file in the
nearest existing parent directory.

An output file is replaced.  An output directory that already holds files is only written
into when it holds the outputs of a run with the same configuration tree (re-running a
command refreshes its own outputs) or with ``--overwrite``.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

SUMMARY = "summary.json"


class OutputError(ValueError):
    """An output target that cannot or must not be written (one-line message)."""


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists():
        if p.parent == p:
            break
        p = p.parent
    return p


def _probe_writable(directory: Path, flag: str, target: Path) -> None:
    """Create and remove a temporary file in ``directory`` (works as root, whose permission
    checks always pass, and on read-only file systems)."""
    if not directory.is_dir():
        raise OutputError(f"{flag} {target}: {directory} is not a directory")
    try:
        fd, name = tempfile.mkstemp(prefix=".anchorwbc-probe-", dir=directory)
    except OSError as exc:
        raise OutputError(f"{flag} {target}: cannot write in {directory} "
                          f"({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(name)


def _same_run(directory: Path, config: Mapping[str, Any] | None) -> bool:
    """The directory holds a previous summary of a run with this configuration tree."""
    try:
        previous = json.loads((directory / SUMMARY).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return config is not None and isinstance(previous, dict) and \
        previous.get("config") == json.loads(json.dumps(config))


def check_output_dir(path: str | Path, *, overwrite: bool = False,
                     config: Mapping[str, Any] | None = None, flag: str = "--out") -> Path:
    """Check that ``path`` can take a run's outputs (see the module docstring)."""
    target = Path(path)
    if target.exists():
        if not target.is_dir():
            raise OutputError(f"{flag} {target}: exists and is not a directory")
        if any(target.iterdir()) and not overwrite and not _same_run(target, config):
            raise OutputError(f"{flag} {target}: the directory is not empty and holds another "
                              f"run's outputs; use --overwrite or another directory")
        _probe_writable(target, flag, target)
    else:
        _probe_writable(_nearest_existing(target), flag, target)
    return target


def check_output_file(path: str | Path, *, flag: str) -> Path:
    """Check that the file ``path`` can be written (an existing file is replaced): not a
    directory, and its directory (or nearest existing parent) writable."""
    target = Path(path)
    if target.is_dir():
        raise OutputError(f"{flag} {target}: is a directory, a file name is needed")
    parent = target.parent if target.parent.exists() else _nearest_existing(target.parent)
    _probe_writable(parent, flag, target)
    return target
