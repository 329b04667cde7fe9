#!/usr/bin/env python3
"""Peak memory of the long commands at a million points (issue 9; table in docs/ROBUSTNESS.md).

    python3 benches/memory_1m.py WORK [--bin target/release/pointweave] [--threads 2]

Writes three clouds into WORK (seeded), then runs each command once under `/usr/bin/time -v`
and prints command, points, peak RSS, RSS per million points and wall time:
  disc1M.ply    the disc height field with 4 round holes of `compare_mesh.py --size big`
                (compare_boundary.make_cloud(1_000_000, HOLES[:4], seed 7), true normals)
  sphere1M.ply  1,000,000 points on the unit sphere, Gaussian noise 0.2% of the diagonal
  torus1M.ply   1,000,000 points uniform by area on a torus (R 1, r 0.35), no noise
Needs numpy.
"""
import argparse
import json
import os
import re
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_boundary import HOLES, make_cloud, write_ply  # noqa: E402


def write_xyz(path, p):
    head = f"ply\nformat binary_little_endian 1.0\nelement vertex {len(p)}\n"
    head += "property double x\nproperty double y\nproperty double z\nend_header\n"
    with open(path, "wb") as f:
        f.write(head.encode())
        f.write(np.ascontiguousarray(p, dtype="<f8").tobytes())


def make_inputs(work):
    disc = os.path.join(work, "disc1M.ply")
    if not os.path.exists(disc):
        pts, _, normals = make_cloud(1_000_000, HOLES[:4], 7, False)
        write_ply(disc, pts, normals)
    sphere = os.path.join(work, "sphere1M.ply")
    if not os.path.exists(sphere):
        rng = np.random.default_rng(1)
        g = rng.normal(size=(1_000_000, 3))
        p = g / np.linalg.norm(g, axis=1, keepdims=True)
        diag = float(np.linalg.norm(p.max(0) - p.min(0)))
        write_xyz(sphere, p + rng.normal(0.0, 0.002 * diag, p.shape))
    torus = os.path.join(work, "torus1M.ply")
    if not os.path.exists(torus):
        rng = np.random.default_rng(2)
        big, small, n = 1.0, 0.35, 1_000_000
        u = rng.uniform(0, 2 * np.pi, 4 * n)
        v = rng.uniform(0, 2 * np.pi, 4 * n)
        keep = rng.uniform(0, 1, 4 * n) < (big + small * np.cos(v)) / (big + small)  # area density
        u, v = u[keep][:n], v[keep][:n]
        ring = big + small * np.cos(v)
        write_xyz(torus, np.stack([ring * np.cos(u), ring * np.sin(u), small * np.sin(v)], axis=1))
    return disc, sphere, torus


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("work")
    ap.add_argument("--bin", default=os.path.join(os.path.dirname(__file__), "..", "target", "release", "pointweave"))
    ap.add_argument("--threads", default="2")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    disc, sphere, torus = make_inputs(a.work)
    out = lambda name: os.path.join(a.work, name)  # noqa: E731
    runs = [
        ("mesh (auto)", disc, ["mesh", disc, "-o", out("disc_mesh.ply")]),
        ("mesh --method snap", torus, ["mesh", torus, "-o", out("torus_snap.ply"), "--method", "snap"]),
        ("smooth", sphere, ["smooth", sphere, "-o", out("sphere_smooth.ply")]),
        ("normals", sphere, ["normals", sphere, "-o", out("sphere_normals.ply")]),
        ("boundary", disc, ["boundary", disc, "-o", out("disc_loops.json")]),
    ]
    print("| command | points | peak RSS MB | MB per million points | wall s |\n|---|--:|--:|--:|--:|")
    for name, src, args in runs:
        r = subprocess.run(["/usr/bin/time", "-v", a.bin, *args, "--json", "-j", a.threads],
                           capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"{name} failed: {r.stderr.strip().splitlines()[-1:]}")
        rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr).group(1)) / 1024
        wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", r.stderr).group(1)
        secs = sum(float(x) * 60 ** i for i, x in enumerate(reversed(wall.split(":"))))
        info = subprocess.run([a.bin, "info", src, "--json"], capture_output=True, text=True, check=True)
        points = json.loads(info.stdout)["points"]
        print(f"| {name} | {points} | {rss:.0f} | {rss * 1e6 / points:.0f} | {secs:.1f} |", flush=True)


if __name__ == "__main__":
    main()
