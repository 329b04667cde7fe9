#!/usr/bin/env python3
"""Smoothing accuracy against the peers (issue 8), on the smoothing cases of ../shared/peers/bench.py.

  python3 benches/compare_smooth.py WORK [--pointweave target/release/pointweave] [--cases a,b]

WORK is a bench.py work folder whose smoothing peers have run:
  python3 ../shared/peers/bench.py prep DATA WORK
  python3 ../shared/peers/bench.py run WORK --tasks smooth
For every case, pointweave smooths the points-only input with the true noise level (from the case's
meta json or its synthetic json), with σ estimated (`--sigma auto`), and the input mesh where the
case has one; every output is scored with metrics.py smooth (RMS distance to the truth) and
compared with the best point peer (PCL MLS, CGAL jet, CGAL bilateral) and the best mesh peer
(Open3D / MeshLab Laplacian and Taubin) from WORK/results.jsonl. One line per case.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
PEERS = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "peers"))
sys.path.insert(0, PEERS)
import metrics as mt  # noqa: E402

POINT_PEERS = ["pcl_mls_r40", "cgal_jet_k40", "cgal_bilateral_k40"]
MESH_PEERS = ["o3d_laplacian10", "o3d_taubin10", "pml_laplacian10", "pml_taubin10"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("work")
    ap.add_argument("--pointweave", default=os.path.join(HERE, "..", "target", "release", "pointweave"))
    ap.add_argument("--cases", default="")
    a = ap.parse_args()
    results = {}
    for line in open(os.path.join(a.work, "results.jsonl")):
        if line.strip():
            r = json.loads(line)
            if r.get("task") == "smooth" and r.get("m"):
                results[(r["case"], r["peer"])] = r["m"]["after_rms"]
    inp = os.path.join(a.work, "in")
    cases = sorted({c for c, _ in results})
    if a.cases:
        cases = a.cases.split(",")
    out_dir = os.path.join(a.work, "out", "pointweave-smooth")
    os.makedirs(out_dir, exist_ok=True)
    for case in cases:
        meta = json.load(open(os.path.join(inp, f"smooth.{case}.meta.json")))
        sigma = meta["sigma"] if "sigma" in meta else json.load(open(meta["analytic_json"]))["sigma"]
        best_pts = min((results[(case, p)], p) for p in POINT_PEERS if (case, p) in results)
        mesh_in = os.path.join(inp, f"smooth.{case}.mesh.off")
        runs = [("true", meta["pts"], repr(float(sigma))), ("auto", meta["pts"], "auto")]
        if os.path.exists(mesh_in):
            runs.append(("mesh", mesh_in, repr(float(sigma))))
        line = f"{case}: best point peer {best_pts[1]} {1000 * best_pts[0]:.3f}‰"
        best_mesh = [(results[(case, p)], p) for p in MESH_PEERS if (case, p) in results]
        if best_mesh:
            m = min(best_mesh)
            line += f", best mesh peer {m[1]} {1000 * m[0]:.3f}‰"
        for mode, path, s in runs:
            out = os.path.join(out_dir, f"{case}.{mode}.ply")
            p = subprocess.run([a.pointweave, "smooth", path, "-o", out, "--sigma", s, "--json"],
                               stdout=subprocess.PIPE, check=True)
            j = json.loads(p.stdout)
            m = mt.smooth_metrics(out, meta["ref"], before=meta["pts"], analytic=meta.get("analytic_json"))
            ref = min(best_mesh)[0] if mode == "mesh" else best_pts[0]
            lam = j["lambda"] if isinstance(j["lambda"], (int, float)) else float("inf")
            line += (f" | {mode}: {1000 * m['after_rms']:.3f}‰ (x{m['after_rms'] / ref:.2f}, "
                     f"σ {j['sigma']['value'] / sigma:.2f}σ, λ {lam:.3g}, {j['stages']['solve']:.1f} s)")
        print(line, flush=True)


if __name__ == "__main__":
    main()
