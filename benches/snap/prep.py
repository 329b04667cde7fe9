#!/usr/bin/env python3
"""prep.py : inputs for the closed-surface peer comparison, as bench.py prep does for "recon".
For every case writes in/<case>.ply (points + normals), in/<case>.pts.ply (points only) and
in/<case>.meta.json (s, r20.. as bench.py spacing_stats, ref mesh, expected genus, original file).
Normals: synthetic = the file's true normals; real = area-weighted vertex normals of the
reference mesh (meshkit.vertex_normals, same as bench.py prep_case for "mesh" cases)."""
import json, os, sys
import numpy as np
sys.path.insert(0, "/work/shared/peers")
import meshkit as mk  # noqa: E402
from bench import spacing_stats  # noqa: E402  (identical s / r20 / r30 / r40)

SB = "/work/snap-bench"
W = os.path.dirname(os.path.abspath(__file__))
SYN = [("sphere_s0", "sphere_n20000_s0.ply", "sphere", 0), ("sphere_sp0.1", "sphere_n20000_sp0.1.ply", "sphere", 0),
       ("torus_s0", "torus_n20000_s0.ply", "torus", 1), ("torus_sp0.1", "torus_n20000_sp0.1.ply", "torus", 1),
       ("dtorus_s0", "dtorus_n20000_s0.ply", "dtorus", 2), ("dtorus_sp0.1", "dtorus_n20000_sp0.1.ply", "dtorus", 2),
       ("genus3_clean", "genus3_n20000.clean.ply", "genus3", 3), ("genus3_sp0.1", "genus3_n20000_sp0.1.ply", "genus3", 3)]
REAL = [("bunny00", 0), ("refined_elephant", 3), ("knot1", 1), ("anchor_dense", 4),
        ("double-torus-example", 2), ("eight", 2), ("armadillo", 0), ("bull", 0)]


def catalogue_source(name):
    for l in open(SB + "/real/catalogue.txt"):
        if l.startswith("#"):
            continue
        f = l.split()
        if f and f[0] == name:
            return "/work/data/" + f[-1]
    raise KeyError(name)


def main():
    os.makedirs(W + "/in", exist_ok=True)
    cases = []
    for name, f, shape, g in SYN:
        src = SB + "/synth/" + f
        p = mk.load(src)
        assert p.N is not None, src
        cases.append((name, src, p.V, p.N, SB + "/synth/%s_ref.ply" % shape, g, "synthetic", "file (true)"))
    for name, g in REAL:
        src = SB + "/real/%s.ply" % name
        ref = catalogue_source(name)
        P = mk.load(src).V
        m = mk.load(ref)
        used = np.unique(m.F)
        remap = -np.ones(len(m.V), dtype=np.int64); remap[used] = np.arange(len(used))
        V, F = m.V[used], remap[m.F]
        assert len(V) == len(P) and np.abs(V - P).max() <= 1e-6 * mk.bbox(V)[2], name
        cases.append((name, src, P, mk.vertex_normals(V, F), ref, g, "real", "ref mesh area-weighted"))
    for name, src, V, N, ref, g, kind, nsrc in cases:
        base = os.path.join(W, "in", name)
        mk.write_ply(base + ".ply", V, None, N)
        mk.write_ply(base + ".pts.ply", V)
        meta = {"case": name, "kind": kind, "src": src, "ref": ref, "expected_genus": g, "normals": nsrc,
                "n": int(len(V)), "diag": mk.bbox(V)[2], "inp": base + ".ply", "pts": base + ".pts.ply"}
        meta.update(spacing_stats(V))
        json.dump(meta, open(base + ".meta.json", "w"), indent=1)
        print("prep %-22s n=%6d s=%.6g ref=%s" % (name, len(V), meta["s"], os.path.basename(ref)), flush=True)


if __name__ == "__main__":
    main()
