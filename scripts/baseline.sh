#!/usr/bin/env bash
# Results rule (c): the stand and walk summaries of this checkout, for
# scripts/compare_summaries.py against another checkout's (docs/performance.md).
#   scripts/baseline.sh OUT    -> OUT/{stand,walk_p,walk_s,walk_pa}/summary.json (~2 min)
# Run it with the checkout's own package first on PYTHONPATH (e.g. PYTHONPATH=src) to
# compare two worktrees from one venv.
set -euo pipefail
out=${1:?usage: scripts/baseline.sh OUT}
mkdir -p "$out"
anchorwbc stand --out "$out/stand" --overwrite --no-progress > "$out/stand.log"
anchorwbc walk --controller proposed --out "$out/walk_p" --overwrite --no-progress > "$out/walk_p.log"
anchorwbc walk --controller standard --out "$out/walk_s" --overwrite --no-progress > "$out/walk_s.log"
anchorwbc walk --controller passive --out "$out/walk_pa" --overwrite --no-progress > "$out/walk_pa.log"
echo "summaries in $out/{stand,walk_p,walk_s,walk_pa}/summary.json"
