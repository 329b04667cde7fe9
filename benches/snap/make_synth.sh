#!/bin/bash
# synthetic closed clouds for the snap benchmark (run under nice)
set -euo pipefail
S=/work/shared/peers/synth.py; O=/work/snap-bench/synth
mkdir -p $O
python3 $S $O --n 20000 --noise 0 --shapes sphere,torus,dtorus --seed 0
for sh in sphere torus dtorus; do
  rel=$(python3 - $O/${sh}_n20000_s0.clean.ply <<'PY'
import sys; sys.path.insert(0, "/work/shared/peers")
import numpy as np, meshkit as mk
from scipy.spatial import cKDTree
V = mk.load(sys.argv[1]).V
d, _ = cKDTree(V).query(V, k=2); s = d[:, 1].mean(); diag = mk.bbox(V)[2]
print("%.9g" % (0.1 * s / diag)); print("%s spacing=%.6g diag=%.6g sigma=%.6g" % (sys.argv[1], s, diag, 0.1*s), file=sys.stderr)
PY
)
  python3 $S $O --n 20000 --noise $rel --shapes $sh --seed 0 --tag ${sh}_n20000_sp0.1
done
python3 $S $O --n 1000000 --noise 0 --shapes torus --seed 0
