#!/usr/bin/env python3
"""Curve reconstruction at scale: `pointweave curve` on a noisy 3D helix against the true order,
timed end to end (read, order, write), with SciPy's kNN query on the same points measured in the
same run as the yardstick (no peer orders curves; the kNN query alone is the first thing any
implementation has to do).

The helix: n points (default 1M) on 50 turns of radius 1 and pitch 0.2, Gaussian noise of half a
spacing in the normal plane, shuffled (seed 1); the permutation is kept to check the order.

Usage: python3 benches/compare_curve.py --pointweave target/release/pointweave [--n 1000000]
       [--runs 3] [--threads 2] [--work DIR] [--out results.json] [--md table.md]
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peerbench as pb  # noqa: E402


def helix(n, seed=1, turns=50, radius=1.0, pitch=0.2):
    rng = np.random.default_rng(seed)
    c = pitch / (2 * np.pi)
    t = np.linspace(0, turns * 2 * np.pi, n)
    speed = np.hypot(radius, c)
    p = np.stack([radius * np.cos(t), radius * np.sin(t), c * t], 1)
    tangent = np.stack([-radius * np.sin(t), radius * np.cos(t), np.full_like(t, c)], 1) / speed
    normal = np.stack([-np.cos(t), -np.sin(t), np.zeros_like(t)], 1)
    binormal = np.cross(tangent, normal)
    spacing = speed * t[-1] / (n - 1)
    sigma = 0.5 * spacing
    p = p + (normal * rng.normal(size=(n, 1)) + binormal * rng.normal(size=(n, 1))) * sigma
    perm = rng.permutation(n)
    return p[perm], perm, spacing


def write_ply(path, p):
    with open(path, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty double x\n"
                 "property double y\nproperty double z\nend_header\n" % len(p)).encode())
        f.write(np.ascontiguousarray(p, dtype="<f8").tobytes())


def order_quality(obj_path, perm):
    """Fraction of polyline steps that join true neighbours, and whether the order is monotone."""
    with open(obj_path) as fh:
        line = next(l for l in fh if l.startswith("l "))
    order = np.array(line.split()[1:], dtype=np.int64) - 1
    true = perm[order]
    steps = np.diff(true)
    return {"points": int(len(order)), "true_neighbour_steps": float(np.mean(np.abs(steps) == 1)),
            "wrong_steps": int(np.sum(np.abs(steps) != 1)),
            "monotone": bool((steps > 0).all() or (steps < 0).all())}


def scipy_knn(points, k, threads):
    from scipy.spatial import cKDTree
    t = time.perf_counter()
    tree = cKDTree(points)
    tree.query(points, k=k + 1, workers=threads)
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pointweave", required=True)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--work", default="/tmp/pointweave-curve-bench")
    ap.add_argument("--out", default=None)
    ap.add_argument("--md", default=None)
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    points, perm, spacing = helix(args.n)
    cloud = os.path.join(args.work, "helix_%d.ply" % args.n)
    write_ply(cloud, points)
    out = os.path.join(args.work, "helix_%d.obj" % args.n)
    rounds = []
    for r in range(args.runs):
        pb.wait_idle(60)
        stdout, _, tm = pb.run_timed([args.pointweave, "curve", cloud, "-o", out, "--json", "-j", str(args.threads)],
                                     args.work, "pointweave_%d" % r, args.threads, 600)
        report = pb.last_json(stdout) or {}
        knn_s = scipy_knn(points, 6, args.threads)
        rounds.append({"pointweave": tm, "stages": report.get("stages"), "timings": report.get("timings"),
                       "scipy_knn_s": knn_s, "ratio": knn_s / tm["wall_s"] if tm.get("wall_s") else None})
    quality = order_quality(out, perm)
    results = {"commit": pb.commit_info(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
               "machine": pb.machine_info(), "n": args.n, "spacing": spacing, "threads": args.threads,
               "rounds": rounds, "quality": quality}
    walls = [x["pointweave"].get("wall_s") for x in rounds]
    knns = [x["scipy_knn_s"] for x in rounds]
    ratios = [x["ratio"] for x in rounds if x["ratio"]]
    md = ("| n | pointweave curve, end to end s | SciPy cKDTree kNN-6 alone s | SciPy kNN / pointweave "
          "(per round) | peak RSS MB | true-neighbour steps | monotone |\n|---|---|---|---|---|---|---|\n"
          "| %d | %s | %s | **%s** (%s) | %s | %s | %s |\n" % (
              args.n, pb.fmt(pb.med(walls)), pb.fmt(pb.med(knns)), pb.fmt(pb.med(ratios), 2),
              ", ".join(pb.fmt(r, 2) for r in ratios), pb.fmt(pb.med([x["pointweave"].get("peak_rss_mb") for x in rounds]), 0),
              "%.6f" % quality["true_neighbour_steps"], quality["monotone"]))
    pb.write_results(args.out or os.path.join(args.work, "results.json"), results, md, args.md)


if __name__ == "__main__":
    main()
