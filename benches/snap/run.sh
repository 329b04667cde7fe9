#!/bin/bash
# Reproduces the closed-surface peer comparison in /work/snap-bench/peers.
#   ./run.sh            resumable (jobs already in results.jsonl are skipped)
#   ./run.sh --force    rerun everything (results.jsonl is appended to; later records win)
# Everything runs under nice -n 10 (the script re-executes itself under nice).
set -euo pipefail
if [ "$(nice)" -lt 10 ]; then exec nice -n $((10 - $(nice))) "$0" "$@"; fi
cd "$(dirname "$0")"
cp /work/pw-bin/pointweave ./pointweave                # pointweave is run from this copy
python3 prep.py                                        # in/<case>.{ply,pts.ply,meta.json}
python3 run_peers.py "$@"                              # out/<case>.<tool>.*, results.jsonl
python3 table.py > table.md                            # table + per-tool summary
