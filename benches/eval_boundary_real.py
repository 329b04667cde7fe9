#!/usr/bin/env python3
"""Score `pointweave boundary` on clouds made of the vertices of real meshes with boundaries.

    eval_boundary_real.py --data DATA [--pointweave BIN] [--work DIR] [--normals given|estimated|both]
                          [--models a,b,...] [--threads 2] [--json results.json]

DATA is the folder of ../shared/data/get-data.sh. The models are the DATASETS.md tables "Disc
topology, one boundary loop" and "Genus 0 with several boundary loops", plus the five more of
DATA/catalogue.md's classes (a) and (b) (mannequin-devil, lion-head, lion, mech-holes-shark,
holes): every mesh of the development set with a boundary; with --set closed (or all) the closed
meshes of DATASETS.md, where the right answer is no loop and no chain. For each model:

* The cloud is the mesh's referenced vertices (unreferenced ones are dropped), written as binary
  PLY x y z (estimated normals) or x y z nx ny nz (given: area-weighted vertex normals of the mesh,
  the reference normals of DATASETS.md).
* Ground truth: the mesh's boundary edges (edges with one incident face), chained into loops; the
  truth points are the vertices of those loops.
* Scores: number of closed loops found vs the mesh's loop count, precision / recall of the found
  loop vertices against the truth vertices, open chains, and per true loop the found loop that
  shares most vertices with it, with the share of the true loop it covers and the cyclic Kendall
  tau of the common vertices (1 = same cyclic order, either direction).
* Above the bound: a true loop is *required* when its equivalent radius (perimeter / 2π) is at
  least the run's `guaranteed_hole_radius`, the appendix-A bound `R / (2 cos(γ/2))` at the
  median reach (boundary::detect's docs; the synthetic criteria of issue 5 ask for holes at
  least that large), else *optional* (a missing triangle, or a hole a few vertices round, leaves
  no trace in the vertex positions the bound can vouch for). The column "ok≥bound" asks: no open
  chain, as many closed loops as required loops or more but not more than true loops, precision
  >= 0.9 against every true vertex, and recall >= 0.9 of the required loops' vertices. The plain
  "ok" (every true loop, as the issue words it) is reported beside it.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

DISC = [
    "mannequin-devil", "lion-head", "cylinder_locally_refined", "mushroom", "three_peaks", "cylinder", "poly2x^2+y^2-0.062500",
    "plane", "patch-01", "mesh_with_border", "oblong-shuffled", "patch-30", "patch-20", "nefertiti",
]
MULTI = ["ChineseDragon-10kv", "blade", "lion", "mech-holes-shark", "holes", "head", "pig"]
# DATASETS.md "Closed surfaces of various genus": the right answer is no loop and no chain.
CLOSED = [
    "refined_elephant", "bunny00", "armadillo", "diplodocus", "man", "fandisk_large", "bear", "bear_bis", "bull",
    "homer", "dino", "anchor_dense", "retinal", "knot1", "triceratops", "elephant", "rotor_small", "knot",
    "blobby-shuffled", "blobby", "bunny", "elk", "ellipe0.003", "hand", "handle", "sphere966", "cube-meshed",
    "larger_sphere",
]


def read_off(path):
    """Vertices and faces of an OFF/COFF/NOFF file (extra columns such as colours ignored)."""
    with open(path) as f:
        lines = [l.split("#", 1)[0].split() for l in f]
    lines = [l for l in lines if l]
    i = 0
    if lines[0][0].upper().endswith("OFF"):
        head = lines[0][1:]
        i = 1
        if not head:
            head = lines[1]
            i = 2
    else:
        head = lines[0]
        i = 1
    nv, nf = int(head[0]), int(head[1])
    v = np.array([[float(t) for t in l[:3]] for l in lines[i:i + nv]])
    faces = []
    for l in lines[i + nv:i + nv + nf]:
        c = int(l[0])
        faces.append([int(t) for t in l[1:1 + c]])
    return v, faces


def boundary_loops(faces):
    """Loops of boundary edges (edges of exactly one face) as vertex lists, walked without
    relying on consistent face orientation (some files, e.g. oblong-shuffled, mix it)."""
    count = {}
    for f in faces:
        for a, b in zip(f, f[1:] + f[:1]):
            key = (min(a, b), max(a, b))
            count[key] = count.get(key, 0) + 1
    adj = {}
    for (a, b), c in count.items():
        if c == 1:
            adj.setdefault(a, []).append(b)
            adj.setdefault(b, []).append(a)
    loops, used = [], set()
    for start in sorted(adj):
        for first in sorted(adj[start]):
            if (min(start, first), max(start, first)) in used:
                continue
            loop, b = [start], first
            used.add((min(start, b), max(start, b)))
            while b != start:
                loop.append(b)
                cands = [c for c in adj[b] if (min(b, c), max(b, c)) not in used]
                if not cands:
                    break
                c = cands[0]
                used.add((min(b, c), max(b, c)))
                b = c
            loops.append(loop)
    return loops


def vertex_normals(v, faces):
    n = np.zeros_like(v)
    for f in faces:
        p0 = v[f[0]]
        for j in range(1, len(f) - 1):
            c = np.cross(v[f[j]] - p0, v[f[j + 1]] - p0)  # twice the area, area-weighted
            for w in (f[0], f[j], f[j + 1]):
                n[w] += c
    return n


def write_ply(path, pts, normals=None):
    cols = pts if normals is None else np.hstack([pts, normals])
    props = ["x", "y", "z"] + ([] if normals is None else ["nx", "ny", "nz"])
    header = "ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(pts)
    header += "".join("property double %s\n" % p for p in props) + "end_header\n"
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(np.ascontiguousarray(cols, dtype="<f8").tobytes())


def cyclic_tau(truth, found):
    """Kendall tau of the common vertices of two cyclic orders, best rotation and direction."""
    common = set(truth) & set(found)
    t = [x for x in truth if x in common]
    pos = {x: i for i, x in enumerate(x for x in found if x in common)}
    r = np.array([pos[x] for x in t])
    m = len(r)
    if m < 3:
        return float("nan")
    best = -1.0
    for seq in (r, r[::-1]):
        # relabel the found positions so that truth vertex `shift` comes first (64 starts tried)
        for shift in range(0, m, max(1, m // 64)):
            s = (seq - seq[shift]) % m
            s = np.roll(s, -shift)
            inv = count_inversions(list(s))
            tau = 1.0 - 4.0 * inv / (m * (m - 1))
            best = max(best, tau)
    return best


def count_inversions(a):
    if len(a) < 2:
        return 0
    mid = len(a) // 2
    left, right = a[:mid], a[mid:]
    inv = count_inversions(left) + count_inversions(right)
    left.sort()
    right.sort()
    i = j = 0
    while i < len(left) and j < len(right):
        if left[i] <= right[j]:
            i += 1
        else:
            inv += len(left) - i
            j += 1
    return inv


def evaluate(model, path, mode, args):
    v, faces = read_off(path)
    used = sorted({i for f in faces for i in f})
    remap = {old: new for new, old in enumerate(used)}
    faces = [[remap[i] for i in f] for f in faces]
    v = v[used]
    truth_loops = boundary_loops(faces)
    truth = set(i for l in truth_loops for i in l)
    os.makedirs(args.work, exist_ok=True)
    stem = os.path.join(args.work, "%s.%s" % (model.replace("^", "_"), mode))
    normals = vertex_normals(v, faces) if mode == "given" else None
    write_ply(stem + ".ply", v, normals)
    cmd = [args.pointweave, "boundary", stem + ".ply", "-o", stem + ".json", "--json", "-q",
           "-j", str(args.threads)]
    t0 = time.time()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t0
    row = {"model": model, "normals": mode, "points": len(v), "true_loops": len(truth_loops),
           "true_points": len(truth), "wall_s": wall}
    if proc.returncode != 0:
        row["error"] = proc.stderr.strip()
        return row
    out = json.load(open(stem + ".json"))
    report = json.loads(proc.stdout) if proc.stdout.strip() else {}
    bound = report.get("guaranteed_hole_radius", 0.0)
    required = [l for l in truth_loops if loop_radius(v, l) >= bound]
    required_points = set(i for l in required for i in l)
    loops = out["loops"]
    closed = [l for l in loops if l["closed"]]
    found = set(out["boundary_points"])
    tp = len(found & truth)
    row.update({
        "closed_loops": len(closed), "open_chains": len(loops) - len(closed),
        "found_points": len(found),
        "precision": tp / len(found) if found else float("nan"),
        "recall": tp / len(truth) if truth else float("nan"),
        "kinds": [l["kind"] for l in closed],
    })
    per = []
    for tl in truth_loops:
        ts = set(tl)
        best = max(loops, key=lambda l: len(ts & set(l["indices"])), default=None)
        if best is None or not ts & set(best["indices"]):
            per.append({"len": len(tl), "cover": 0.0, "tau": float("nan")})
            continue
        idx = best["indices"][:-1] if best["closed"] and best["indices"][0] == best["indices"][-1] \
            else best["indices"]
        per.append({"len": len(tl), "cover": len(ts & set(idx)) / len(ts),
                    "tau": cyclic_tau(tl, idx), "closed": best["closed"]})
    row["per_loop"] = per
    if not truth_loops:
        row["ok"] = not loops
    else:
        row["ok"] = (len(closed) == len(truth_loops) and row["open_chains"] == 0
                     and row["precision"] >= 0.9 and row["recall"] >= 0.9)
    row["required_loops"] = len(required)
    row["bound"] = bound
    row["recall_required"] = (len(found & required_points) / len(required_points)
                              if required_points else float("nan"))
    row["ok_bound"] = (row["open_chains"] == 0 and len(required) <= len(closed) <= len(truth_loops)
                       and (not found or row["precision"] >= 0.9)
                       and (not required_points or row["recall_required"] >= 0.9))
    return row


def loop_radius(v, loop):
    """Equivalent radius of a closed polygon: its perimeter over 2π."""
    p = v[loop]
    return float(np.sum(np.linalg.norm(p - np.roll(p, -1, axis=0), axis=1))) / (2 * np.pi)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True)
    ap.add_argument("--pointweave", default="target/release/pointweave")
    ap.add_argument("--work", default="/tmp/pw-boundary-real")
    ap.add_argument("--normals", choices=["given", "estimated", "both"], default="both")
    ap.add_argument("--models", default=None)
    ap.add_argument("--set", choices=["boundary", "closed", "all"], default="boundary",
                    help="the meshes with boundary (default), the closed ones, or both")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    default = {"boundary": DISC + MULTI, "closed": CLOSED, "all": DISC + MULTI + CLOSED}[args.set]
    models = args.models.split(",") if args.models else default
    modes = ["estimated", "given"] if args.normals == "both" else [args.normals]
    rows = []
    print("| model | V | normals | true loops | ≥ bound | closed found | open | precision | recall | "
          "recall ≥ bound | min cover | min tau | s | ok | ok≥bound |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|")
    for m in models:
        path = os.path.join(args.data, "bunny/bunny.off" if m == "bunny" else "cgal/data/meshes/%s.off" % m)
        for mode in modes:
            r = evaluate(m, path, mode, args)
            rows.append(r)
            if "error" in r:
                print("| %s | %d | %s | %d | error: %s |" % (m, r["points"], mode, r["true_loops"],
                                                            r["error"][:80]))
                continue
            covers = [p["cover"] for p in r["per_loop"]]
            taus = [p["tau"] for p in r["per_loop"] if p["tau"] == p["tau"]]
            print("| %s | %d | %s | %d | %d | %d | %d | %.3f | %.3f | %.3f | %.3f | %s | %.2f | %s | %s |" % (
                m, r["points"], mode, r["true_loops"], r["required_loops"], r["closed_loops"],
                r["open_chains"], r["precision"], r["recall"], r["recall_required"],
                min(covers) if covers else float("nan"), "%.3f" % min(taus) if taus else "-", r["wall_s"],
                "ok" if r["ok"] else "**FAIL**", "ok" if r["ok_bound"] else "**FAIL**"))
            sys.stdout.flush()
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    ok = sum(r.get("ok", False) for r in rows)
    ok_bound = sum(r.get("ok_bound", False) for r in rows)
    print("\n%d of %d runs meet loop count and P/R >= 0.9 (closed meshes: no loop, no chain)" % (ok, len(rows)))
    print("%d of %d runs meet them for the loops above the appendix-A bound (ok≥bound)" % (ok_bound, len(rows)))


if __name__ == "__main__":
    main()
