#!/usr/bin/env python3
"""make_1m_real.py MESH OUT.ply [--n 1000000] [--seed 0] : a random, area-uniform sample of N points on
the closed mesh MESH, with the normals of the faces they lie on (outward: the mesh's orientation, flipped
if its signed volume is negative), as a binary PLY (x y z nx ny nz). The 1M-point resampling of a real
model for the issue 7 speed comparison; MESH itself is the reference surface for metrics.py."""
import argparse
import sys

import numpy as np

sys.path.insert(0, "/work/shared/peers")
import meshkit as mk  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("mesh")
ap.add_argument("out")
ap.add_argument("--n", type=int, default=1_000_000)
ap.add_argument("--seed", type=int, default=0)
a = ap.parse_args()
g = mk.load(a.mesh)
V, F = np.asarray(g.V, float), np.asarray(g.F)
A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
cr = np.cross(B - A, C - A)
area = 0.5 * np.linalg.norm(cr, axis=1)
sign = 1.0 if np.einsum("ij,ij->", A, cr) >= 0 else -1.0  # 6 × signed volume
rng = np.random.default_rng(a.seed)
f = rng.choice(len(F), size=a.n, p=area / area.sum())
r1, r2 = rng.random(a.n), rng.random(a.n)
s = np.sqrt(r1)
P = (1 - s)[:, None] * A[f] + (s * (1 - r2))[:, None] * B[f] + (s * r2)[:, None] * C[f]
N = sign * cr[f] / np.maximum(np.linalg.norm(cr[f], axis=1), 1e-300)[:, None]
mk.write_ply(a.out, P, None, N)
print("%s: %d points on %d faces of %s (signed volume %s)" % (a.out, a.n, len(F), a.mesh, "+" if sign > 0 else "-"))
