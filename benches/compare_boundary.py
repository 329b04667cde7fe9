#!/usr/bin/env python3
"""Compare `pointweave boundary` (boundary points and loops) with PCL's BoundaryEstimation and
Open3D's compute_boundary_points on height-field discs with holes of known ground truth.

    compare_boundary.py [--size small|big] [--n N] [--holes H] [--seed 7] [--noise]
                        [--runs 3] [--threads 2] [--out results.json] [--markdown table.md]
                        [--work DIR] [--pointweave BIN] [--source REPO] [--only ops]
                        [--timeout 1800] [--wait-idle SECONDS] [--regen]
                        [--pcl-k 30] [--pcl-thresh 1.5708] [--o3d-radius r30] [--o3d-max-nn 30]
                        [--o3d-angle 90] [--tol-spacings 2]

Modelled on compare_graph.py / compare_param.py (helpers in peerbench.py). In short:

* Test cloud (numpy, fixed seed): the height field z = 0.2 sin(2x) cos(2y) over the unit disc with
  H circular holes (HOLES below, the first H; the same list as crates/pointweave/tests/boundary.rs:
  radius >= 0.10, well separated, inside the disc). --size small: n = 20000, 4 holes (quick
  check); --size big: n = 1,000,000, 6 holes; --n/--holes override. The xy positions are a
  jittered sunflower spiral (as pointweave-testkit shapes::disc_height_field): point i at radius
  sqrt((i + 0.5)/n), angle i*pi*(3 - sqrt(5)) + theta0 (theta0 uniform in [0, 2pi) from the
  seed), jitter uniform +-0.25*spacing in x and y (spacing = sqrt(pi/n)), redrawn while it leaves
  the unit disc (at most 16 draws, then unjittered); then the points inside a hole are dropped.
  --noise adds Gaussian noise sigma = 0.1 spacing to x, y, z (normals stay the true ones).
  Written once as WORK/<name>.ply (binary float32 x y z nx ny nz, true upward normals; every tool
  reads this file) with WORK/<name>.gt.npz (ground truth); both are reused unless --regen.
* Ground truth: the vertices on the boundary of the 2D alpha-shape of the noise-free xy
  positions (the float32 values of the file when noise-free), alpha = 3 spacings: scipy Delaunay
  of xy, triangles with circumradius <= alpha kept, a vertex is a boundary point iff it ends an
  edge with exactly one kept triangle on its sides (the Rust test helper
  pointweave-testkit boundaries::alpha_boundary_xy). Every GT point is labelled with its nearest
  true boundary (0 = rim, 1..H = hole), by | |xy - c| - r |.
* Tools, each run a fresh process under `/usr/bin/time -v` (peerbench.run_timed) with
  OMP_NUM_THREADS=RAYON_NUM_THREADS=threads:
    - pw_loops   pointweave boundary IN -o OUT.json --json -j T   (detection + loops; scored:
                 OUT.json "boundary_points", the points on the loops; loops checked per boundary)
    - pw_points  pointweave boundary IN -o OUT.json --points-only --json -j T (detection only)
    - pcl        run_pcl.sh boundary IN OUT.ply k 30 thresh 1.5708 (pcl_boundary_estimation,
                 single-threaded; OUT.ply.flags = one 0/1 per input point; the PCL binary alone
                 is timed by the wrapper in OUT.ply.time: its wall time is PCL's core time, the
                 whole wrapper also converts PLY -> PCD -> PLY)
    - o3d        run_open3d.py boundary IN OUT.ply --radius R30 --max_nn 30 --angle 90
                 (t.geometry.PointCloud.compute_boundary_points with the file's normals; R30 =
                 mean distance to the 30th neighbour, as shared/peers/bench.py; OUT.ply.flags;
                 core time = its `core_s`)
  Core times: pointweave's `timings.boundary` of the --json report (the boundary_loops call; not
  reading or writing), PCL's binary wall time, Open3D's core_s. Wall = the whole process.
* Scores for every tool against the GT, on point indices: precision = |D & G| / |D|, recall =
  |D & G| / |G|, F1; and the tolerant variant of shared/peers/metrics.py (a detected point is
  correct within tol = 2 x mean nearest-neighbour distance of a GT point, a GT point is found
  within tol of a detected point). Recall is also split per true boundary.
* pointweave loops (pw_loops): closed loops / open chains; every loop is assigned the true
  boundary nearest to most of its vertices; a boundary is "ok" iff exactly one closed loop
  follows it (and the rim's loop is kind "outer", holes' "hole").
* Each of --runs rounds runs every tool once in the order above; timings are medians over rounds;
  ratios peer / pointweave (wall and core) are computed within a round, then the median taken,
  against pw_points (detection only, what the peers do) and pw_loops. Scores come from round 1.
* On a shared machine --wait-idle S waits (up to S s) before every run for an idle machine;
  every run records `others_cores` (machine busy CPU minus the run's own, per wall second).
"""
import argparse
import datetime
import json
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time

import numpy as np

from peerbench import spacing_stats, wait_idle, fmt, get, med, sh, machine_info, run_timed, last_json, commit_info, write_results, parse_gnu_time  # noqa: E402

PEERS = "/work/shared/peers"
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)

OPS = ["pw_loops", "pw_points", "pcl", "o3d"]
NAMES = {"pw_loops": "pointweave boundary (loops)", "pw_points": "pointweave boundary --points-only",
         "pcl": "PCL pcl_boundary_estimation", "o3d": "Open3D compute_boundary_points"}

# (centre, radius) of the holes; the first H are used (same list as crates/pointweave/tests/boundary.rs).
HOLES = [((0.45, 0.0), 0.13), ((-0.45, 0.05), 0.14), ((0.0, 0.45), 0.12), ((0.05, -0.45), 0.15),
         ((0.4, 0.42), 0.10), ((-0.42, -0.4), 0.11), ((-0.4, 0.42), 0.10), ((0.0, 0.0), 0.13)]
SIZES = {"small": (20000, 4), "big": (1000000, 6)}
AMPLITUDE = 0.2


# --------------------------------------------------------------------------- cloud and ground truth
def height(x, y):
    return AMPLITUDE * np.sin(2 * x) * np.cos(2 * y)


def height_normal(x, y):
    a = 2 * AMPLITUDE
    fx = a * np.cos(2 * x) * np.cos(2 * y)
    fy = -a * np.sin(2 * x) * np.sin(2 * y)
    nrm = np.stack([-fx, -fy, np.ones_like(x)], 1)
    return nrm / np.linalg.norm(nrm, axis=1, keepdims=True)


def sunflower_xy(n, rng):
    """Jittered sunflower spiral over the unit disc (vectorised; redraws outside the disc)."""
    theta0 = 2 * np.pi * rng.random()
    i = np.arange(n, dtype=np.float64)
    r = np.sqrt((i + 0.5) / n)
    ang = i * np.pi * (3 - np.sqrt(5)) + theta0
    bx, by = r * np.cos(ang), r * np.sin(ang)
    jit = 0.25 * np.sqrt(np.pi / n)
    x, y = bx.copy(), by.copy()
    todo = np.arange(n)
    for _ in range(16):
        if len(todo) == 0:
            break
        x[todo] = bx[todo] + rng.uniform(-jit, jit, len(todo))
        y[todo] = by[todo] + rng.uniform(-jit, jit, len(todo))
        todo = todo[x[todo] ** 2 + y[todo] ** 2 > 1.0]
    x[todo], y[todo] = bx[todo], by[todo]  # 16 draws outside: keep the spiral point
    return x, y


def make_cloud(n, holes, seed, noise):
    """-> (noisy-or-not positions float64 (m,3), noise-free positions (m,3), normals (m,3))."""
    rng = np.random.default_rng(seed)
    x, y = sunflower_xy(n, rng)
    keep = np.ones(n, dtype=bool)
    for (cx, cy), r in holes:
        keep &= (x - cx) ** 2 + (y - cy) ** 2 >= r * r
    x, y = x[keep], y[keep]
    clean = np.stack([x, y, height(x, y)], 1)
    normals = height_normal(x, y)
    pts = clean
    if noise:
        sigma = 0.1 * np.sqrt(np.pi / n)
        pts = clean + np.random.default_rng(seed + 100).normal(0.0, sigma, clean.shape)
    return pts, clean, normals


def write_ply(path, V, N):
    arr = np.empty(len(V), dtype=[(p, "<f4") for p in ("x", "y", "z", "nx", "ny", "nz")])
    for c, p in enumerate("xyz"):
        arr[p] = V[:, c]
        arr["n" + p] = N[:, c]
    hdr = "ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(V)
    hdr += "".join("property float %s\n" % p for p in arr.dtype.names) + "end_header\n"
    with open(path, "wb") as fh:
        fh.write(hdr.encode())
        fh.write(arr.tobytes())


def read_ply_xyz(path):
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    n = int(next(l.split()[2] for l in data[:end].decode().splitlines() if l.startswith("element vertex")))
    arr = np.frombuffer(data, dtype=[(p, "<f4") for p in ("x", "y", "z", "nx", "ny", "nz")], count=n, offset=end)
    return np.stack([arr["x"], arr["y"], arr["z"]], 1).astype(np.float64)


def alpha_boundary_xy(xy, alpha):
    """Boundary vertices of the 2D alpha-shape (see alpha_boundary_xy in pointweave-testkit)."""
    from scipy.spatial import Delaunay

    n = len(xy)
    tri = Delaunay(xy).simplices.astype(np.int64)
    a, b, c = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    ab = np.hypot(*(a - b).T)
    bc = np.hypot(*(b - c).T)
    ca = np.hypot(*(c - a).T)
    area2 = np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    with np.errstate(divide="ignore", invalid="ignore"):
        kept = (area2 > 0) & (ab * bc * ca / (2 * area2) <= alpha)
    t = tri[kept]
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    keys = np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])
    u, cnt = np.unique(keys, return_counts=True)
    one = u[cnt == 1]
    mask = np.zeros(n, dtype=bool)
    mask[one // n] = True
    mask[one % n] = True
    return mask, {"triangles": int(len(tri)), "kept_triangles": int(kept.sum()), "boundary_edges": int(len(one))}


def nearest_boundary(xy, holes):
    """Index of the nearest true boundary (0 = rim = unit circle, 1..H = holes) of every point."""
    circles = [((0.0, 0.0), 1.0)] + list(holes)
    d = np.stack([np.abs(np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) - r) for (cx, cy), r in circles], 1)
    return np.argmin(d, 1).astype(np.int16)




def prepare(a, work):
    n, h = a.n, a.holes
    name = "disc_n%d_h%d_s%d%s" % (n, h, a.seed, "_noise" if a.noise else "")
    ply, gtf = os.path.join(work, name + ".ply"), os.path.join(work, name + ".gt.npz")
    holes = HOLES[:h]
    if a.regen or not (os.path.exists(ply) and os.path.exists(gtf)):
        t = time.time()
        pts, clean, normals = make_cloud(n, holes, a.seed, a.noise)
        write_ply(ply, pts, normals)
        pts = read_ply_xyz(ply)  # the float32 values every tool sees
        xy = clean[:, :2] if a.noise else pts[:, :2]
        t1 = time.time()
        gt, info = alpha_boundary_xy(xy, 3.0 * np.sqrt(np.pi / n))
        label = nearest_boundary(xy, holes)
        t2 = time.time()
        st = spacing_stats(pts, ks=(30,))
        np.savez(gtf, gt=gt, label=label, clean_xy=xy, s=st["s"], r30=st["r30"], **{k: v for k, v in info.items()})
        print("generated %s: %d points, %d GT boundary points (cloud %.1f s, alpha shape %.1f s)" % (
            ply, len(pts), gt.sum(), t1 - t, t2 - t1), file=sys.stderr, flush=True)
    z = np.load(gtf)
    pts = read_ply_xyz(ply)
    return {"name": name, "ply": ply, "points": pts, "gt": z["gt"], "label": z["label"], "s": float(z["s"]),
            "r30": float(z["r30"]), "holes": holes, "n": n,
            "alpha_info": {k: int(z[k]) for k in ("triangles", "kept_triangles", "boundary_edges")}}


# --------------------------------------------------------------------------- scoring
def score(det_idx, C):
    """Index-based and tolerant precision / recall / F1 of the detected indices against the GT."""
    from scipy.spatial import cKDTree

    pts, gt, label = C["points"], C["gt"], C["label"]
    n = len(pts)
    det = np.zeros(n, dtype=bool)
    det_idx = np.asarray(det_idx, dtype=np.int64)
    if len(det_idx):
        if det_idx.min() < 0 or det_idx.max() >= n:
            return {"error": "index out of range"}
        det[det_idx] = True
    nd, ng = int(det.sum()), int(gt.sum())
    tp = int((det & gt).sum())
    p = tp / nd if nd else None
    r = tp / ng if ng else None
    res = {"detected": nd, "gt_points": ng, "true_positives": tp, "precision": p, "recall": r,
           "f1": (2 * p * r / (p + r) if p and r else 0.0) if p is not None and r is not None else None}
    tol = 2 * C["s"]
    res["tol"] = tol
    if nd and ng:
        dp, _ = cKDTree(pts[gt]).query(pts[det], distance_upper_bound=tol * 1.0001)
        dr, _ = cKDTree(pts[det]).query(pts[gt], distance_upper_bound=tol * 1.0001)
        pt, rt = float((dp <= tol).mean()), float((dr <= tol).mean())
        res.update(precision_tol=pt, recall_tol=rt, f1_tol=2 * pt * rt / (pt + rt) if pt + rt else 0.0)
    res["recall_per_boundary"] = [float((det & gt & (label == b)).sum() / max(1, (gt & (label == b)).sum()))
                                  for b in range(len(C["holes"]) + 1)]
    return res


def loop_check(loops, C):
    """Per true boundary: the closed loops / open chains following it (majority of vertices)."""
    pts = C["points"]
    nb = len(C["holes"]) + 1
    xy = pts[:, :2]
    closed = [0] * nb
    open_ = [0] * nb
    kinds = [[] for _ in range(nb)]
    per_loop = []
    gt = C["gt"]
    for l in loops:
        idx = np.asarray(l.get("indices", []), dtype=np.int64)
        if len(idx) == 0:
            per_loop.append({"points": 0, "closed": l.get("closed"), "kind": l.get("kind")})
            continue
        lab = nearest_boundary(xy[idx], C["holes"])
        votes = np.bincount(lab, minlength=nb)
        b = int(votes.argmax())
        (closed if l.get("closed") else open_)[b] += 1
        if l.get("closed"):
            kinds[b].append(l.get("kind"))
        per_loop.append({"points": int(len(idx)), "closed": l.get("closed"), "kind": l.get("kind"), "boundary": b,
                         "vote_share": float(votes[b] / len(idx)), "in_gt_share": float(gt[idx].mean())})
    ok = [closed[b] == 1 and kinds[b][0] == ("outer" if b == 0 else "hole") for b in range(nb)]
    return {"closed_per_boundary": closed, "open_per_boundary": open_, "kinds_per_boundary": kinds,
            "boundary_ok": ok, "boundaries_ok": int(sum(ok)), "boundaries": nb, "loops": per_loop}


# --------------------------------------------------------------------------- running
def run_round(r, a, C, work, ops):
    res = {}
    T = a.threads
    inp = C["ply"]
    first = r == 0
    for op in ops:
        tag = "%s.%s.r%d" % (C["name"], op, r)
        waited = wait_idle(a.wait_idle) if a.wait_idle > 0 else None
        entry = {"load1_before": os.getloadavg()[0]}
        if waited is not None:
            entry["waited_for_idle_s"] = waited
        if op.startswith("pw_"):
            out = os.path.join(work, "%s.%s.r%d.json" % (C["name"], op, r))
            cmd = [a.pointweave, "boundary", inp, "-o", out, "--json", "-j", str(T)]
            if op == "pw_points":
                cmd.insert(5, "--points-only")
        else:
            out = os.path.join(work, "%s.%s.r%d.ply" % (C["name"], op, r))
            if op == "pcl":
                cmd = ["bash", os.path.join(PEERS, "run_pcl.sh"), "boundary", inp, out, "k", str(a.pcl_k),
                       "thresh", str(a.pcl_thresh)]
            else:
                cmd = [sys.executable, os.path.join(PEERS, "run_open3d.py"), "boundary", inp, out,
                       "--radius", "%.9g" % a.o3d_radius_abs, "--max_nn", str(a.o3d_max_nn),
                       "--angle", str(a.o3d_angle)]
        entry["cmd"] = " ".join(cmd)
        so, se, tm = run_timed(cmd, work, tag, T, a.timeout)
        entry["process"] = tm
        ok = "error" not in tm and not tm.get("timeout")
        det = None
        if op.startswith("pw_"):
            rep = last_json(so)
            if rep:
                entry["report"] = {k: rep.get(k) for k in ("boundary_points", "detected", "k", "gamma_degrees",
                                                           "gamma_low_degrees", "median_reach",
                                                           "guaranteed_hole_radius", "closed_loops",
                                                           "open_chains", "stages", "timings", "graph")}
                entry["core_s"] = get(rep, "timings.boundary")
                entry["closed_loops"] = rep.get("closed_loops")
                entry["open_chains"] = rep.get("open_chains")
            elif ok:
                entry["note"] = "no JSON report on stdout"
            if ok and os.path.exists(out):
                with open(out) as fh:
                    body = json.load(fh)
                det = body.get("boundary_points", [])
                if first and op == "pw_loops":
                    entry["loop_check"] = loop_check(body.get("loops", []), C)
        else:
            if op == "pcl" and os.path.exists(out + ".time"):
                pt = parse_gnu_time(out + ".time")
                entry["core_s"] = pt.get("wall_s")
                entry["core_peak_rss_mb"] = pt.get("peak_rss_mb")
            if op == "o3d":
                rep = last_json(se)
                if rep:
                    entry["report"] = rep
                    entry["core_s"] = rep.get("core_s")
            if ok and os.path.exists(out + ".flags"):
                fl = np.loadtxt(out + ".flags", dtype=np.int64).ravel()
                if len(fl) != len(C["points"]):
                    entry["note"] = "flags: %d values for %d points" % (len(fl), len(C["points"]))
                else:
                    det = np.nonzero(fl)[0]
            elif ok:
                entry["note"] = "no flags file"
        if first and det is not None:
            entry["score"] = score(det, C)
        if not a.keep:
            for f in (out, out + ".flags", out + ".time"):
                if os.path.exists(f):
                    os.remove(f)
        res[op] = entry
        st = tm.get("error") or tm.get("timeout")
        sc = entry.get("score", {})
        print("  round %d %-10s wall %s core %s  P %s R %s  %s" % (
            r + 1, op, fmt(tm.get("wall_s")), fmt(entry.get("core_s")), fmt(sc.get("precision")),
            fmt(sc.get("recall")), ("FAILED: " + str(st)[:300]) if st else entry.get("note", "")),
            file=sys.stderr, flush=True)
    return res


# --------------------------------------------------------------------------- summary
def summarize(rounds, ops):
    s = {}
    for op in ops:
        e = {"wall_s": med([get(rd, op + ".process.wall_s") for rd in rounds]),
             "core_s": med([get(rd, op + ".core_s") for rd in rounds]),
             "peak_rss_mb": med([get(rd, op + ".process.peak_rss_mb") for rd in rounds]),
             "cpu_per_wall": med([get(rd, op + ".process.cpu_per_wall") for rd in rounds])}
        for base in ("pw_points", "pw_loops"):
            if op.startswith("pw_") or base not in ops:
                continue
            for kind, path in (("wall", "process.wall_s"), ("core", "core_s")):
                rs = []
                for rd in rounds:
                    p, o = get(rd, op + "." + path), get(rd, base + "." + path)
                    rs.append(p / o if p is not None and o else None)
                e["ratio_%s_vs_%s" % (kind, base)] = med(rs)
                e["ratios_%s_vs_%s" % (kind, base)] = rs
        s[op] = e
    return s


def ratio(x):
    return "%.2f" % x if x else "—"


def markdown(meta, s, rounds, ops):
    L = ["| | |", "|---|---|"]
    meta = dict(meta, binary="%s (built %s, sha256 %s...)" % (
        meta["pointweave"]["binary"], meta["pointweave"]["binary_mtime"], meta["pointweave"]["binary_sha256"]))
    for key in ("machine", "date", "commit", "binary", "input", "points", "gt", "parameters", "threads", "runs", "load"):
        L.append("| %s | %s |" % (key, meta.get(key)))
    r0 = rounds[0] if rounds else {}
    L += ["", "Scores (round 1): P/R/F1 on point indices against the alpha-shape GT; tol = the same within "
          "2 x mean NN distance (%s). Times: medians over rounds; ratio = peer / pointweave within a round "
          "(median), against `--points-only` and, after the slash, against the loops run." % fmt(meta.get("tol"), 5),
          "",
          "| tool | detected | P | R | F1 | P tol | R tol | F1 tol | wall s | core s | peak RSS MB | "
          "wall ratio | core ratio | loops closed/open |",
          "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for op in ops:
        e, sc = s[op], (r0.get(op) or {}).get("score") or {}
        st = get(r0, op + ".process.error") or get(r0, op + ".process.timeout")
        if op.startswith("pw_"):
            wr = cr = "1"
        else:
            wr = "%s / %s" % (ratio(e.get("ratio_wall_vs_pw_points")), ratio(e.get("ratio_wall_vs_pw_loops")))
            cr = "%s / %s" % (ratio(e.get("ratio_core_vs_pw_points")), ratio(e.get("ratio_core_vs_pw_loops")))
        loops = "—"
        if op == "pw_loops":
            loops = "%s / %s" % (get(r0, op + ".closed_loops"), get(r0, op + ".open_chains"))
        L.append("| %s%s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            NAMES[op], " (FAILED)" if st else "", sc.get("detected", "—"), fmt(sc.get("precision")),
            fmt(sc.get("recall")), fmt(sc.get("f1")), fmt(sc.get("precision_tol")), fmt(sc.get("recall_tol")),
            fmt(sc.get("f1_tol")), fmt(e["wall_s"]), fmt(e["core_s"]),
            "%.0f" % e["peak_rss_mb"] if e["peak_rss_mb"] else "—", wr, cr, loops))
    L.append("")
    L += ["Recall per true boundary (round 1; 0 = rim, 1.. = holes):", "",
          "| tool | " + " | ".join(str(b) for b in range(meta["boundaries"])) + " |",
          "|---|" + "---:|" * meta["boundaries"]]
    for op in ops:
        rb = get(r0, op + ".score.recall_per_boundary")
        if rb:
            L.append("| %s | %s |" % (NAMES[op], " | ".join("%.3f" % x for x in rb)))
    lc = get(r0, "pw_loops.loop_check")
    if lc:
        L += ["", "pointweave loops per true boundary (round 1): exactly one closed loop of the right kind "
              "for %d of %d boundaries." % (lc["boundaries_ok"], lc["boundaries"]), "",
              "| boundary | closed loops | open chains | kinds | ok |", "|---|---:|---:|---|---|"]
        for b in range(lc["boundaries"]):
            L.append("| %s | %d | %d | %s | %s |" % ("rim" if b == 0 else "hole %d" % b, lc["closed_per_boundary"][b],
                                                  lc["open_per_boundary"][b],
                                                  ", ".join(map(str, lc["kinds_per_boundary"][b])) or "—",
                                                  "yes" if lc["boundary_ok"][b] else "NO"))
    for op in ("pw_loops", "pw_points"):
        rep = get(r0, op + ".report")
        if rep:
            L += ["", "%s (round 1): %s detected, %s boundary points, k %s, gamma %s deg (low %s), guaranteed hole "
                  "radius %s; stages (s) %s; loop graph %s." % (
                      NAMES[op], rep.get("detected"), rep.get("boundary_points"), rep.get("k"),
                      fmt(rep.get("gamma_degrees"), 1), fmt(rep.get("gamma_low_degrees"), 1),
                      fmt(rep.get("guaranteed_hole_radius"), 4),
                      ", ".join("%s %s" % (k, fmt(v)) for k, v in (rep.get("stages") or {}).items()),
                      json.dumps(rep.get("graph")) if op == "pw_loops" else "—")]
    oc = [(get(e, "process.others_cores"), op, i + 1) for i, rd in enumerate(rounds) for op, e in rd.items()
          if get(e, "process.others_cores") is not None]
    if oc:
        shared = sorted([x for x in oc if x[0] > 0.1], key=lambda x: -x[0])
        L += ["", "Other processes during the runs (cores): median %.2f, max %.2f; runs above 0.1 core: %s." % (
            statistics.median([x[0] for x in oc]), max(x[0] for x in oc),
            ", ".join("%s r%d (%.2f)" % (op, r, v) for v, op, r in shared) if shared else "none")]
    fails = sorted({op for rd in rounds for op, e in rd.items()
                    if get(e, "process.error") or get(e, "process.timeout")})
    if fails:
        L += ["", "Failed runs: " + ", ".join(fails) + " (see the JSON for the messages)."]
    return "\n".join(L) + "\n"


# --------------------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", choices=sorted(SIZES), default="small")
    ap.add_argument("--n", type=int, help="spiral points before the holes (overrides --size)")
    ap.add_argument("--holes", type=int, help="number of holes, at most %d (overrides --size)" % len(HOLES))
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--noise", action="store_true", help="Gaussian noise sigma = 0.1 spacing")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="results.json")
    ap.add_argument("--markdown")
    ap.add_argument("--work", help="scratch folder, keeps the clouds (default: a temporary folder, removed)")
    ap.add_argument("--keep", action="store_true", help="keep the tools' outputs in WORK")
    ap.add_argument("--regen", action="store_true", help="regenerate the cloud and GT even if in WORK")
    ap.add_argument("--pointweave", default=os.path.join(REPO, "target/release/pointweave"))
    ap.add_argument("--source", default=REPO, help="git checkout the binary was built from (commit in the report)")
    ap.add_argument("--only", help="comma-separated subset of " + ",".join(OPS))
    ap.add_argument("--timeout", type=int, default=1800, help="seconds per process")
    ap.add_argument("--wait-idle", type=float, default=0, metavar="SECONDS")
    ap.add_argument("--pcl-k", type=int, default=30)
    ap.add_argument("--pcl-thresh", type=float, default=1.5708)
    ap.add_argument("--o3d-radius", default="r30", help="'r30' (mean distance to the 30th neighbour) or a number")
    ap.add_argument("--o3d-max-nn", type=int, default=30)
    ap.add_argument("--o3d-angle", type=float, default=90)
    a = ap.parse_args()
    n0, h0 = SIZES[a.size]
    a.n = a.n or n0
    a.holes = h0 if a.holes is None else a.holes
    if not 0 <= a.holes <= len(HOLES):
        raise SystemExit("--holes: 0..%d" % len(HOLES))
    ops = OPS if not a.only else [o for o in OPS if o in a.only.split(",")]
    for tool in ("/usr/bin/time", a.pointweave if any(o.startswith("pw_") for o in ops) else None):
        if tool and not os.path.exists(tool):
            raise SystemExit("missing %s (build with: cargo build --release)" % tool)
    work = a.work or tempfile.mkdtemp(prefix="compare_boundary.")
    os.makedirs(work, exist_ok=True)
    C = prepare(a, work)
    a.o3d_radius_abs = C["r30"] if a.o3d_radius == "r30" else float(a.o3d_radius)
    meta = {
        "machine": machine_info(),
        "date": datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "commit": commit_info(a.source),
        "input": "%s (height-field disc, spiral n=%d, seed %d, %d holes%s)" % (
            C["ply"], a.n, a.seed, a.holes, ", noise 0.1 spacing" if a.noise else ", no noise"),
        "points": len(C["points"]),
        "gt": "%d boundary points (2D alpha shape, alpha = 3 spacings = %.5g; %d of %d Delaunay triangles kept)" % (
            int(C["gt"].sum()), 3 * np.sqrt(np.pi / a.n), C["alpha_info"]["kept_triangles"],
            C["alpha_info"]["triangles"]),
        "parameters": "pointweave defaults (delaunay criterion); PCL k %d thresh %g; Open3D radius %.5g (%s) "
                      "max_nn %d angle %g" % (a.pcl_k, a.pcl_thresh, a.o3d_radius_abs, a.o3d_radius,
                                              a.o3d_max_nn, a.o3d_angle),
        "threads": a.threads,
        "runs": a.runs,
        "load": "load average before: %s" % " ".join("%.1f" % x for x in os.getloadavg()),
        "tol": 2 * C["s"],
        "spacing": {"sqrt_pi_over_n": float(np.sqrt(np.pi / a.n)), "mean_nn": C["s"], "r30": C["r30"]},
        "boundaries": a.holes + 1,
        "holes": [{"centre": list(c), "radius": r} for c, r in C["holes"]],
        "pointweave": {"binary": os.path.abspath(a.pointweave), "version": sh("%s --version" % a.pointweave),
                       "binary_mtime": sh("date -r %s '+%%Y-%%m-%%d %%H:%%M:%%S %%Z'" % a.pointweave),
                       "binary_sha256": sh("sha256sum %s | cut -c1-16" % a.pointweave)},
        "versions": {"numpy": np.__version__, "python": platform.python_version(),
                     "scipy": sh("%s -c 'import scipy; print(scipy.__version__)'" % sys.executable),
                     "open3d": sh("%s -c 'import open3d; print(open3d.__version__)'" % sys.executable),
                     "pcl": sh("dpkg-query -W -f='${Version}' pcl-tools")},
        "thread_setting": "OMP_NUM_THREADS=RAYON_NUM_THREADS=%d, OMP_WAIT_POLICY=PASSIVE for every process; "
                          "pointweave -j %d; PCL single-threaded; Open3D OpenMP" % (a.threads, a.threads),
    }
    rounds = [run_round(r, a, C, work, ops) for r in range(a.runs)]
    meta["load"] += ", after: %s" % " ".join("%.1f" % x for x in os.getloadavg())
    s = summarize(rounds, ops)
    write_results(a.out, {"meta": meta, "summary": s, "rounds": rounds}, markdown(meta, s, rounds, ops), a.markdown)
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
