#!/usr/bin/env python3
"""Compare pointweave's all-points kNN and normal estimation with Open3D and PCL.

    compare_normals.py FILE [--k 16] [--runs 5] [--threads 2] [--out results.json] [--markdown table.md]
                       [--work DIR] [--pointweave BIN] [--driver BIN] [--only ops] [--timeout 1800]

FILE is a PLY point cloud whose vertex normals are the true normals (e.g. /work/data/synth/*.ply).
See benches/README.md for what is measured and how. In short:

* The positions of FILE are written once to WORK/points.ply (float32 x y z, same order, no
  normals) and WORK/points.pcd (pcl_ply2pcd, binary); every tool reads those, so none can reuse
  the true normals. The true normals of FILE are only used for scoring.
* Every tool run is a fresh process under `/usr/bin/time -v` (whole-process wall time, peak RSS,
  CPU use) with OMP_NUM_THREADS=RAYON_NUM_THREADS=threads; inside the process the core call is
  timed separately (not imports, not reading or writing files):
    - o3d_knn      Open3D tensor NearestNeighborSearch(points).knn_index() [build] then
                   knn_search(points, k+1) [query] (the point itself is the first result)
    - o3d_normals  Open3D estimate_normals(KDTreeSearchParamKNN(k))
    - o3d_orient   the same, then orient_normals_consistent_tangent_plane(k) (timed alone)
    - pcl_normals  pcl_normal_estimation points.pcd out.pcd -k K; core = the time the tool
                   prints ("Computed normals in X ms"), the binary's wall time is kept as well
    - pw_knn       bench_driver knn (pointweave KdTree::new + neighbourhood::compute, and kiddo 6)
    - pw_normals   pointweave normals points.ply -o out.ply --k K --orient none -j T --json
    - pw_orient    the same with --orient mst
  pointweave's core times come from the `timings` object of its --json report (stages whose
  name mentions read/write/load/save/io are not core); without it, the process wall time is used.
* Each of the --runs rounds runs every tool once, in the order above; each timing is the median
  over rounds, each ratio (peer / pointweave) is computed within a round, then the median taken.
* Accuracy (first round): mean unoriented angle to the true normals (degrees), and for oriented
  outputs the share of normals with a positive dot product with the true normal ("outward").

Worker mode (used internally, one fresh process per Open3D run):
    compare_normals.py --worker {o3d_knn,o3d_normals,o3d_orient} IN OUT K
"""
import argparse
import datetime
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from peerbench import parse_gnu_time, fmt, get, med, sh, machine_info, run_timed, last_json, write_results  # noqa: E402

PEERS = "/work/shared/peers"
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)

OPS = ["o3d_knn", "o3d_normals", "o3d_orient", "pcl_normals", "pw_knn", "pw_normals", "pw_orient"]


# --------------------------------------------------------------------------- worker (Open3D)
def worker(argv):
    """One Open3D operation in this (fresh) process; prints a JSON line with the core timings."""
    op, inp, out, k = argv[0], argv[1], argv[2], int(argv[3])
    import open3d as o3d

    info = {"op": op, "open3d": o3d.__version__, "k": k}
    pcd = o3d.io.read_point_cloud(inp)
    pcd.normals = o3d.utility.Vector3dVector()  # no normals in points.ply anyway; be sure
    info["points"] = len(pcd.points)
    if op == "o3d_knn":
        pts = np.asarray(pcd.points)
        tp = o3d.core.Tensor.from_numpy(pts)
        c = time.process_time()
        t = time.perf_counter()
        nns = o3d.core.nns.NearestNeighborSearch(tp)
        if not nns.knn_index():
            raise SystemExit("knn_index failed")
        t1 = time.perf_counter()
        idx, d2 = nns.knn_search(tp, k + 1)
        t2 = time.perf_counter()
        info.update(build_s=t1 - t, query_s=t2 - t1, core_s=t2 - t, core_cpu_s=time.process_time() - c)
        # Check: the k-th neighbour distance (self excluded) of a few points against brute force.
        d2 = d2.numpy()
        idx = idx.numpy()
        sample = np.linspace(0, len(pts) - 1, 100).astype(np.int64)
        bad = 0
        for i in sample:
            row = d2[i][idx[i] != i][:k]
            ref = np.partition(((pts - pts[i]) ** 2).sum(1), k)[k]  # index 0 is the point itself
            bad += int(abs(row[k - 1] - ref) > 1e-12 * max(ref, 1e-300))
        info["check"] = {"points": len(sample), "kth_distance_mismatch": bad}
    elif op in ("o3d_normals", "o3d_orient"):
        c = time.process_time()
        t = time.perf_counter()
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(knn=k))
        t1 = time.perf_counter()
        info["estimate_s"] = t1 - t
        if op == "o3d_orient":
            pcd.orient_normals_consistent_tangent_plane(k)
            info["orient_s"] = time.perf_counter() - t1
        info["core_s"] = time.perf_counter() - t
        info["core_cpu_s"] = time.process_time() - c  # CPU time of all threads during the core calls
        o3d.io.write_point_cloud(out, pcd)
    else:
        raise SystemExit("unknown worker op " + op)
    print(json.dumps(info))


# --------------------------------------------------------------------------- running


NON_CORE = re.compile(r"read|write|load|save|(^|_)io($|_)|total|wall", re.I)


def flatten_timings(t, prefix=""):
    """{"a": 1, "b": {"c": 2}} -> {"a": 1, "b.c": 2}; numbers only."""
    out = {}
    for key, v in (t or {}).items():
        name = prefix + str(key)
        if isinstance(v, dict):
            out.update(flatten_timings(v, name + "."))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[name] = float(v)
    return out


def seconds_of(t):
    """Flattened timings in seconds (keys ending in `ms`/`_ms` are converted)."""
    flat = flatten_timings(t)
    out = {k: v for k, v in flat.items() if not k.endswith("ms")}
    out.update({k[:-3] + "_s" if k.endswith("_ms") else k[:-2] + "s": v / 1000
                for k, v in flat.items() if k.endswith("ms")})
    return out


def ours_core(report, wall):
    """Core, estimate and orientation seconds from pointweave's --json report.

    `timings` holds the CLI's stages (read, normals, write): every stage whose name mentions
    read/write/load/save/io/total/wall is not core, the rest is the core time. The orientation
    time is the sum of the stages whose name mentions `orient` in `stage_timings` (the library's
    own breakdown) or, failing that, in `timings`; estimate = core - orientation. Without a
    timings object: the process wall time, labelled as such."""
    top = seconds_of((report or {}).get("timings"))
    stages = seconds_of((report or {}).get("stage_timings"))
    core_stages = {k: v for k, v in top.items() if not NON_CORE.search(k)}
    if not core_stages:
        return {"core_s": wall, "estimate_s": wall, "orient_s": None, "timing_source": "process wall time",
                "timings": top, "stage_timings": stages}
    core = sum(core_stages.values())
    orient_keys = [k for k in stages if "orient" in k.lower()] or [k for k in core_stages if "orient" in k.lower()]
    src = stages if any("orient" in k.lower() for k in stages) else core_stages
    orient = sum(src[k] for k in orient_keys) if orient_keys else None
    return {"core_s": core, "estimate_s": core - (orient or 0.0), "orient_s": orient,
            "timing_source": "--json timings" + (" + stage_timings" if stages else ""),
            "timings": top, "stage_timings": stages}


# --------------------------------------------------------------------------- accuracy
def load_normals(path):
    sys.path.insert(0, PEERS)
    import meshkit as mk

    g = mk.load(path)
    return g.V, g.N


def accuracy(out_path, gt_v, gt_n, oriented):
    """Mean unoriented angle (deg) to the true normals and, if oriented, % with dot > 0."""
    try:
        v, n = load_normals(out_path)
    except Exception as e:  # noqa: BLE001 - report, do not abort the benchmark
        return {"error": "cannot read %s: %s" % (out_path, e)}
    if n is None:
        return {"error": "no normals in " + out_path}
    res = {}
    diag = float(np.linalg.norm(gt_v.max(0) - gt_v.min(0)))
    if len(v) == len(gt_v) and np.abs(v - gt_v).max() <= 1e-4 * diag:
        g = gt_n
    else:
        from scipy.spatial import cKDTree

        _, idx = cKDTree(gt_v).query(v)
        g = gt_n[idx]
        res["matched_by_nearest_neighbour"] = True
    nl = np.linalg.norm(n, axis=1)
    gl = np.linalg.norm(g, axis=1)
    ok = np.isfinite(nl) & (nl > 0) & (gl > 0)
    d = (n[ok] / nl[ok, None] * g[ok] / gl[ok, None]).sum(1)
    ang = np.degrees(np.arccos(np.clip(np.abs(d), 0, 1)))
    res.update(points=int(len(v)), invalid_normals=int((~ok).sum()), angle_err_mean_deg=float(ang.mean()),
               angle_err_median_deg=float(np.median(ang)), frac_gt_10deg=float((ang > 10).mean()))
    if oriented:
        res["outward_pct"] = float(100.0 * (d > 0).sum() / max(len(v), 1))
    return res


# --------------------------------------------------------------------------- one round
def run_round(r, a, work, gt_v, gt_n, ops):
    """Runs every selected tool once; returns {op: result dict}."""
    res = {}
    k, T = a.k, a.threads
    pts_ply, pts_pcd = os.path.join(work, "points.ply"), os.path.join(work, "points.pcd")
    first = r == 0
    for op in ops:
        tag = "%s.r%d" % (op, r)
        out = os.path.join(work, op + ".out.ply")
        entry = {}
        if op.startswith("o3d_"):
            cmd = [sys.executable, os.path.abspath(__file__), "--worker", op, pts_ply, out, str(k)]
            so, se, tm = run_timed(cmd, work, tag, T, a.timeout)
            entry.update(process=tm)
            rep = last_json(so)
            if rep:
                entry.update({x: rep[x] for x in rep if x.endswith("_s") or x == "check"})
            if first and op != "o3d_knn" and rep:
                entry["accuracy"] = accuracy(out, gt_v, gt_n, oriented=(op == "o3d_orient"))
        elif op == "pcl_normals":
            out_pcd = os.path.join(work, "pcl.out.pcd")
            so, se, tm = run_timed(["pcl_normal_estimation", pts_pcd, out_pcd, "-k", str(k)], work, tag, T,
                                   a.timeout)
            entry.update(process=tm)
            m = re.search(r"Computed normals in ([\d.eE+-]+) ms", (so or "") + (se or ""))
            entry["binary_wall_s"] = tm.get("wall_s")
            if m:
                entry["estimate_s"] = entry["core_s"] = float(m.group(1)) / 1000
            if first and os.path.exists(out_pcd):
                conv = os.path.join(work, "pcl.out.binary.pcd")
                subprocess.run(["pcl_convert_pcd_ascii_binary", out_pcd, conv, "1"], capture_output=True)
                entry["accuracy"] = accuracy(conv, gt_v, gt_n, oriented=False)
        elif op == "pw_knn":
            cmd = [a.driver, "knn", pts_ply, "--k", str(k), "--threads", str(T), "--runs", "1",
                   "--check", "200" if first else "0"]
            so, se, tm = run_timed(cmd, work, tag, T, a.timeout)
            entry.update(process=tm)
            rep = last_json(so)
            if rep:
                for lib in ("pointweave", "kiddo"):
                    if lib in rep:
                        entry[lib] = {x: rep[lib][x] for x in ("build_s", "query_s", "total_s")}
                entry["core_s"] = rep.get("pointweave", {}).get("total_s")
                if first:
                    entry["check"] = rep.get("check")
                    entry["reader"] = rep.get("reader")
        elif op in ("pw_normals", "pw_orient"):
            orient = "none" if op == "pw_normals" else "mst"
            cmd = [a.pointweave, "normals", pts_ply, "-o", out, "--k", str(k), "--orient", orient, "-j", str(T),
                   "--json"]
            so, se, tm = run_timed(cmd, work, tag, T, a.timeout)
            entry.update(process=tm)
            rep = last_json(so)
            if "error" not in tm and tm.get("wall_s") is not None:
                entry.update(ours_core(rep, tm["wall_s"]))
                if rep is None:
                    entry["note"] = "no JSON report on stdout"
            if first and "error" not in tm and os.path.exists(out):
                entry["accuracy"] = accuracy(out, gt_v, gt_n, oriented=(orient == "mst"))
        res[op] = entry
        status = entry["process"].get("error") or entry["process"].get("timeout")
        print("  round %d %-12s core %s  wall %s  %s" % (
            r + 1, op, fmt(entry.get("core_s")), fmt(entry["process"].get("wall_s")),
            ("FAILED: " + str(status)[:200]) if status else ""), file=sys.stderr, flush=True)
    return res


# --------------------------------------------------------------------------- summary


def summarize(rounds):
    """Medians of every timing, and per-round ratios (peer / pointweave) and their medians."""
    def m(op, path):
        return med([get(rd.get(op, {}), path) for rd in rounds])

    def ratio(peer, ours):
        rs = []
        for rd in rounds:
            p, o = get(rd, peer), get(rd, ours)
            rs.append(p / o if p is not None and o else None)
        return med(rs)

    def osum(rd, op):
        e, o = get(rd, op + ".estimate_s"), get(rd, op + ".orient_s")
        return e + o if e is not None and o is not None else None

    for rd in rounds:  # estimate + orient sums, within the round
        for op in ("o3d_orient", "pw_orient"):
            if op in rd:
                rd[op]["estimate_plus_orient_s"] = osum(rd, op)
    s = {
        "knn_total": {"pointweave": m("pw_knn", "pointweave.total_s"), "open3d": m("o3d_knn", "core_s"),
                      "kiddo": m("pw_knn", "kiddo.total_s"),
                      "ratio_open3d": ratio("o3d_knn.core_s", "pw_knn.pointweave.total_s"),
                      "ratio_kiddo": ratio("pw_knn.kiddo.total_s", "pw_knn.pointweave.total_s")},
        "knn_build": {"pointweave": m("pw_knn", "pointweave.build_s"), "open3d": m("o3d_knn", "build_s"),
                      "kiddo": m("pw_knn", "kiddo.build_s"),
                      "ratio_open3d": ratio("o3d_knn.build_s", "pw_knn.pointweave.build_s")},
        "knn_query": {"pointweave": m("pw_knn", "pointweave.query_s"), "open3d": m("o3d_knn", "query_s"),
                      "kiddo": m("pw_knn", "kiddo.query_s"),
                      "ratio_open3d": ratio("o3d_knn.query_s", "pw_knn.pointweave.query_s")},
        "normals": {"pointweave": m("pw_normals", "estimate_s"), "open3d": m("o3d_normals", "estimate_s"),
                    "pcl": m("pcl_normals", "estimate_s"), "pcl_binary_wall": m("pcl_normals", "binary_wall_s"),
                    "ratio_open3d": ratio("o3d_normals.estimate_s", "pw_normals.estimate_s"),
                    "ratio_pcl": ratio("pcl_normals.estimate_s", "pw_normals.estimate_s")},
        "orient": {"pointweave": m("pw_orient", "orient_s"), "open3d": m("o3d_orient", "orient_s"),
                   "ratio_open3d": ratio("o3d_orient.orient_s", "pw_orient.orient_s")},
        "normals_plus_orient": {"pointweave": m("pw_orient", "estimate_plus_orient_s"),
                                "open3d": m("o3d_orient", "estimate_plus_orient_s"),
                                "ratio_open3d": ratio("o3d_orient.estimate_plus_orient_s",
                                                      "pw_orient.estimate_plus_orient_s")},
        "process": {op: {"wall_s": m(op, "process.wall_s"), "peak_rss_mb": m(op, "process.peak_rss_mb"),
                         "cpu_per_wall": m(op, "process.cpu_per_wall"),
                         "core_cpu_per_wall": med([rd[op]["core_cpu_s"] / rd[op]["core_s"] for rd in rounds
                                                   if rd.get(op, {}).get("core_cpu_s") and rd[op].get("core_s")])}
                    for op in OPS},
    }
    return s


def acc_text(rounds, op, oriented):
    a = get(rounds[0], op + ".accuracy") if rounds else None
    if not a:
        return None
    if "error" in a:
        return "error"
    t = "%.2f°" % a["angle_err_mean_deg"]
    if oriented and "outward_pct" in a:
        t += ", %.2f%% out" % a["outward_pct"]
    return t


def markdown(meta, s, rounds):
    L = []
    L.append("| | |")
    L.append("|---|---|")
    for key in ("machine", "date", "commit", "input", "points", "k", "threads", "runs", "load"):
        L.append("| %s | %s |" % (key, meta.get(key)))
    L.append("")
    L.append("| operation | pointweave s | Open3D s | PCL s | ratio vs Open3D | accuracy (mean angle error; % outward) |")
    L.append("|---|---|---|---|---|---|")

    def row(name, key, acc=""):
        e = s[key]
        L.append("| %s | %s | %s | %s | %s | %s |" % (
            name, fmt(e.get("pointweave")), fmt(e.get("open3d")), fmt(e.get("pcl")),
            ("%.2f" % e["ratio_open3d"]) if e.get("ratio_open3d") else "—", acc))

    chk = get(rounds[0], "pw_knn.check") if rounds else None
    o3chk = get(rounds[0], "o3d_knn.check") if rounds else None
    kacc = []
    if chk:
        kacc.append("pw exact %d/%d" % (chk["points"] - chk["kth_distance_mismatch_pointweave"], chk["points"]))
    if o3chk:
        kacc.append("O3D exact %d/%d" % (o3chk["points"] - o3chk["kth_distance_mismatch"], o3chk["points"]))
    row("kNN all points, build + query", "knn_total", ", ".join(kacc) + (" (k-th distance vs brute force)"
                                                                         if kacc else ""))
    row("kNN: build", "knn_build")
    row("kNN: query", "knn_query")
    pa = [("pw", acc_text(rounds, "pw_normals", False)), ("O3D", acc_text(rounds, "o3d_normals", False)),
          ("PCL", acc_text(rounds, "pcl_normals", False))]
    row("normals (PCA, unoriented)", "normals", "; ".join("%s %s" % (n, t) for n, t in pa if t))
    row("orientation alone (pw MST / O3D tangent plane)", "orient")
    pa = [("pw", acc_text(rounds, "pw_orient", True)), ("O3D", acc_text(rounds, "o3d_orient", True))]
    row("normals + orientation", "normals_plus_orient", "; ".join("%s %s" % (n, t) for n, t in pa if t))
    L.append("")
    kt = s["knn_total"]
    if kt.get("kiddo") is not None:
        L.append("Rust reference, same process as pointweave's kNN: kiddo 6 `ImmutableKdTree` build %s s + query "
                 "%s s = %s s (kiddo / pointweave = %s)." % (
                     fmt(s["knn_build"]["kiddo"]), fmt(s["knn_query"]["kiddo"]), fmt(kt["kiddo"]),
                     ("%.2f" % kt["ratio_kiddo"]) if kt.get("ratio_kiddo") else "—"))
    n = s["normals"]
    if n.get("ratio_pcl"):
        L.append("PCL / pointweave (normals) = %.2f; PCL column = the tool's own \"Computed normals\" time; "
                 "whole `pcl_normal_estimation` process: %s s." % (n["ratio_pcl"], fmt(n.get("pcl_binary_wall"))))
    L.append("")
    L.append("Whole processes (median wall time incl. start-up, reading and writing; peak RSS; CPU time / wall "
             "of the whole process and, for Open3D, of the core calls alone):")
    L.append("")
    L.append("| process | wall s | peak RSS MB | CPU/wall | core CPU/wall |")
    L.append("|---|---|---|---|---|")
    names = {"o3d_knn": "Open3D kNN (python3 + open3d)", "o3d_normals": "Open3D estimate_normals",
             "o3d_orient": "Open3D estimate + orient", "pcl_normals": "pcl_normal_estimation",
             "pw_knn": "bench_driver knn (pointweave and kiddo)", "pw_normals": "pointweave normals --orient none",
             "pw_orient": "pointweave normals --orient mst"}
    for op in OPS:
        p = s["process"][op]
        if p["wall_s"] is None:
            continue
        cc = p.get("core_cpu_per_wall")
        L.append("| %s | %s | %.0f | %.2f | %s |" % (names[op], fmt(p["wall_s"]), p["peak_rss_mb"] or 0,
                                                     p["cpu_per_wall"] or 0, ("%.2f" % cc) if cc else "—"))
    fails = sorted({op for rd in rounds for op, e in rd.items()
                    if e.get("process", {}).get("error") or e.get("process", {}).get("timeout")})
    if fails:
        L.append("")
        L.append("Failed runs: " + ", ".join(fails) + " (see the JSON for the messages).")
    return "\n".join(L) + "\n"


# --------------------------------------------------------------------------- machine


def commit_info():
    c = sh("git -C %s rev-parse --short HEAD" % REPO)
    dirty = sh("git -C %s status --porcelain --untracked-files=no" % REPO)
    return c + (" (+ uncommitted changes in the tree)" if dirty else "")


# --------------------------------------------------------------------------- main
def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        return worker(sys.argv[2:])
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--k", type=int, default=16)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="results.json")
    ap.add_argument("--markdown")
    ap.add_argument("--work", help="scratch folder (default: a temporary folder, removed afterwards)")
    ap.add_argument("--pointweave", default=os.path.join(REPO, "target/release/pointweave"))
    ap.add_argument("--driver", default=os.path.join(REPO, "target/release/bench_driver"))
    ap.add_argument("--only", help="comma-separated subset of " + ",".join(OPS))
    ap.add_argument("--timeout", type=int, default=1800, help="seconds per process")
    a = ap.parse_args()
    ops = OPS if not a.only else [o for o in OPS if o in a.only.split(",")]
    for tool in ("/usr/bin/time", a.driver if "pw_knn" in ops else None,
                 a.pointweave if {"pw_normals", "pw_orient"} & set(ops) else None):
        if tool and not os.path.exists(tool):
            raise SystemExit("missing %s (build with: cargo build --release -p pointweave-cli -p pointweave-benches)"
                             % tool)
    work = a.work or tempfile.mkdtemp(prefix="compare_normals.")
    os.makedirs(work, exist_ok=True)
    sys.path.insert(0, PEERS)
    import meshkit as mk

    t = time.time()
    gt = mk.load(a.file)
    if gt.N is None:
        raise SystemExit("%s has no vertex normals (needed as the truth)" % a.file)
    gt_v, gt_n = gt.V, gt.N
    mk.write_ply(os.path.join(work, "points.ply"), gt_v)
    subprocess.run(["pcl_ply2pcd", "-format", "1", os.path.join(work, "points.ply"), os.path.join(work, "points.pcd")],
                   check=True, capture_output=True)
    print("prepared %d points in %s (%.1f s)" % (len(gt_v), work, time.time() - t), file=sys.stderr)
    meta = {
        "machine": machine_info(),
        "date": datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "commit": commit_info(),
        "input": os.path.abspath(a.file),
        "points": len(gt_v),
        "k": a.k,
        "threads": a.threads,
        "runs": a.runs,
        "load": "load average before: %s" % " ".join("%.1f" % x for x in os.getloadavg()),
        "versions": {"open3d": sh("%s -c 'import open3d; print(open3d.__version__)'" % sys.executable),
                     "pcl-tools": sh("dpkg-query -W -f '${Version}' pcl-tools"),
                     "rustc": sh("rustc --version"), "python": platform.python_version()},
        "thread_setting": "OMP_NUM_THREADS=RAYON_NUM_THREADS=%d, OMP_WAIT_POLICY=PASSIVE for every process; "
                          "pointweave -j %d, bench_driver --threads %d (own rayon pool); no taskset" % (
                              a.threads, a.threads, a.threads),
    }
    rounds = []
    for r in range(a.runs):
        rounds.append(run_round(r, a, work, gt_v, gt_n, ops))
    meta["load"] += ", after: %s" % " ".join("%.1f" % x for x in os.getloadavg())
    s = summarize(rounds)
    write_results(a.out, {"meta": meta, "summary": s, "rounds": rounds}, markdown(meta, s, rounds), a.markdown)
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
