#!/usr/bin/env python3
"""Compare pointweave's graph stage (EMST, Gabriel subgraph, Delaunay cover) with SciPy.

    compare_graph.py FILE [--runs 3] [--threads 2] [--out results.json] [--markdown table.md]
                     [--work DIR] [--pointweave BIN] [--source REPO] [--only ops] [--timeout 1800]
                     [--k-mst 16] [--k-gabriel 8] [--k-cover 12] [--wait-idle SECONDS]

FILE is a PLY point cloud (e.g. /work/data/synth/sphere_n1000000_s0.ply). Modelled on
compare_normals.py; in short:

* The positions of FILE are written once to WORK/points.ply (float32 x y z, same order, nothing
  else); every tool reads that file (pointweave as f64 from the f32 values, SciPy likewise).
* Every tool run is a fresh process under `/usr/bin/time -v` (whole-process wall time, peak RSS,
  CPU use) with OMP_NUM_THREADS=RAYON_NUM_THREADS=threads; inside the process the core call is
  timed separately (not imports, not reading or writing files):
    - pw_mst         pointweave graph points.ply -o out.ply --kind mst --k 16 -j T --json
    - scipy_mst      cKDTree(points) [build] + query(points, k=17, workers=T) [query] (self
                     removed), the symmetrized kNN-16 graph as unique pairs i<j in a CSR matrix
                     [graph], scipy.sparse.csgraph.minimum_spanning_tree [mst]
    - pw_gabriel     pointweave graph ... --kind gabriel --k 8
    - scipy_gabriel  the same kNN and graph steps with k=8, then the Gabriel test [gabriel]: for
                     every candidate edge ab, query(midpoint, k=3, workers=T) and the edge is
                     blocked iff one of those three points other than a, b satisfies
                     (c - a) . (c - b) < 0 (strictly inside the diametral ball; pointweave's
                     predicate, blockers = all points). Three suffice: a point strictly inside
                     is nearer the midpoint than a and b, so the nearest non-endpoint is in them.
    - pw_cover       pointweave graph ... --kind delaunay-cover --k 12 (no peer; timed alone)
  pointweave's core time is the sum of the `stage_timings` of its --json report (knn_seconds +
  graph_seconds; the `timings` object holds read and write only). Its component count and the
  CSR build of the output after graph_seconds are not in the core time.
* On a shared machine, --wait-idle S waits (up to S seconds) before every run until no other
  process uses CPU; every run records `others_cores`, the CPU used by other processes during it
  (machine busy time minus the run's own), and the table lists the runs where it exceeded 0.1.
* Each of the --runs rounds runs every tool once, in the order above; each timing is the median
  over rounds, each ratio (SciPy / pointweave) is computed within a round, then the median taken.
* Exactness (first round): MST total length, edge count and components of both results and the
  edges of one missing in the other; Gabriel candidate (kNN) edge counts, kept edge counts and
  the symmetric difference of the kept edge sets. The output edges are read from the PLY files.

Worker mode (used internally, one fresh process per SciPy run):
    compare_graph.py --worker {scipy_mst,scipy_gabriel} IN OUT_NPY K THREADS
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

from peerbench import parse_gnu_time, busy_cpu_s, wait_idle, fmt, get, med, sh, machine_info, run_timed, last_json, commit_info, write_results  # noqa: E402

PEERS = "/work/shared/peers"
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)

OPS = ["pw_mst", "scipy_mst", "pw_gabriel", "scipy_gabriel", "pw_cover"]


# --------------------------------------------------------------------------- PLY
_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
              "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def read_ply_elements(path, want=("vertex", "edge")):
    """Binary PLY -> {element: structured array} for the elements in `want` whose properties are
    all scalars; elements with list properties (faces) are skipped if all their lists have one
    length, else reading stops there. ASCII PLY is read with numpy.loadtxt (scalar elements only)."""
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.index(b"end_header") + len(b"end_header")
    end = data.index(b"\n", end) + 1
    header = data[:end].decode("ascii", "replace").splitlines()
    fmt = None
    elements = []  # (name, count, [(prop, dtype or ("list", count_t, item_t))])
    for line in header:
        w = line.split()
        if not w:
            continue
        if w[0] == "format":
            fmt = w[1]
        elif w[0] == "element":
            elements.append((w[1], int(w[2]), []))
        elif w[0] == "property":
            if w[1] == "list":
                elements[-1][2].append((w[4], ("list", _PLY_TYPES[w[2]], _PLY_TYPES[w[3]])))
            else:
                elements[-1][2].append((w[2], _PLY_TYPES[w[1]]))
    out = {}
    if fmt == "ascii":
        lines = data[end:].decode().splitlines()
        pos = 0
        for name, count, props in elements:
            if name in want and all(not isinstance(t, tuple) for _, t in props):
                arr = np.loadtxt(lines[pos:pos + count], ndmin=2) if count else np.zeros((0, len(props)))
                rec = np.empty(count, dtype=[(p, t) for p, t in props])
                for c, (p, _) in enumerate(props):
                    rec[p] = arr[:, c]
                out[name] = rec
            pos += count
        return out
    order = "<" if fmt == "binary_little_endian" else ">"
    pos = end
    for name, count, props in elements:
        if all(not isinstance(t, tuple) for _, t in props):
            dt = np.dtype([(p, order + t) for p, t in props])
            if name in want:
                out[name] = np.frombuffer(data, dtype=dt, count=count, offset=pos)
            pos += dt.itemsize * count
        else:  # one list property of constant length (e.g. triangles)
            if len(props) != 1 or count == 0:
                break
            _, (_, ct, it) = props[0]
            first = int(np.frombuffer(data, dtype=order + ct, count=1, offset=pos)[0])
            dt = np.dtype([("n", order + ct), ("i", order + it, (first,))])
            arr = np.frombuffer(data, dtype=dt, count=count, offset=pos)
            if (arr["n"] != first).any():
                break
            if name in want:
                out[name] = arr
            pos += dt.itemsize * count
    return out


def read_points(path):
    v = read_ply_elements(path, want=("vertex",))["vertex"]
    return np.stack([v["x"], v["y"], v["z"]], 1).astype(np.float64)


def read_edges(path):
    """Undirected output edges of a PLY file as sorted unique int64 keys min*n + max."""
    el = read_ply_elements(path, want=("vertex", "edge"))
    n = len(el["vertex"])
    e = el.get("edge")
    if e is None:
        return n, np.zeros(0, np.int64)
    names = e.dtype.names
    a, b = np.asarray(e[names[0]], np.int64), np.asarray(e[names[1]], np.int64)
    return n, np.unique(np.minimum(a, b) * n + np.maximum(a, b))


def write_points_ply(path, v):
    v = np.ascontiguousarray(v, dtype="<f4")
    with open(path, "wb") as fh:
        fh.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\n"
                  "property float y\nproperty float z\nend_header\n" % len(v)).encode())
        fh.write(v.tobytes())


# --------------------------------------------------------------------------- worker (SciPy)
def knn_pairs(points, k, threads, info):
    """cKDTree build + kNN query (self removed) + symmetrized unique pairs i<j with lengths."""
    from scipy.spatial import cKDTree

    n = len(points)
    t0 = time.perf_counter()
    tree = cKDTree(points)
    t1 = time.perf_counter()
    d, idx = tree.query(points, k=k + 1, workers=threads)
    t2 = time.perf_counter()
    # Drop the point itself (normally column 0; with k+1 exact duplicates it may be absent: then
    # drop the farthest, so every row keeps k neighbours).
    self_mask = idx == np.arange(n)[:, None]
    missing = ~self_mask.any(1)
    self_mask[missing, -1] = True
    keep = ~self_mask
    idx = idx[keep].reshape(n, k)
    d = d[keep].reshape(n, k)
    rows = np.repeat(np.arange(n, dtype=np.int64), k)
    cols = idx.ravel().astype(np.int64)
    key = np.minimum(rows, cols) * n + np.maximum(rows, cols)
    key, first = np.unique(key, return_index=True)
    w = d.ravel()[first]
    t3 = time.perf_counter()
    info.update(build_s=t1 - t0, query_s=t2 - t1, knn_s=t2 - t0, graph_s=t3 - t2,
                rows_without_self=int(missing.sum()), zero_length_pairs=int((w == 0).sum()),
                candidate_edges=int(len(key)))
    return tree, key // n, key % n, w


def worker(argv):
    """One SciPy operation in this (fresh) process; prints a JSON line with the core timings and
    writes the result edges (int64 keys min*n + max) to OUT_NPY."""
    op, inp, out, k, threads = argv[0], argv[1], argv[2], int(argv[3]), int(argv[4])
    import scipy
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

    points = read_points(inp)
    n = len(points)
    info = {"op": op, "scipy": scipy.__version__, "numpy": np.__version__, "k": k, "points": n}
    c = time.process_time()
    t = time.perf_counter()
    tree, a, b, w = knn_pairs(points, k, threads, info)
    if op == "scipy_mst":
        t1 = time.perf_counter()
        # minimum_spanning_tree treats the matrix as undirected: the upper triangle suffices.
        # (SciPy drops zero-length edges, i.e. exact duplicate points: zero_length_pairs says how many.)
        g = csr_matrix((w, (a, b)), shape=(n, n))
        t2 = time.perf_counter()
        mst = minimum_spanning_tree(g)
        t3 = time.perf_counter()
        info.update(csr_s=t2 - t1, mst_call_s=t3 - t2, mst_s=info["graph_s"] + (t3 - t1),
                    core_s=t3 - t, core_cpu_s=time.process_time() - c)
        m = mst.tocoo()
        info["edges"] = int(m.nnz)
        info["total_length"] = float(m.data.sum())
        info["components"] = int(connected_components(mst, directed=False)[0])
        info["candidate_components"] = int(connected_components(g, directed=False)[0])
        ea, eb = m.row.astype(np.int64), m.col.astype(np.int64)
    elif op == "scipy_gabriel":
        t1 = time.perf_counter()
        pa, pb = points[a], points[b]
        mid = (pa + pb) * 0.5
        _, near = tree.query(mid, k=3, workers=threads)
        blocked = np.zeros(len(a), dtype=bool)
        for col in range(near.shape[1]):
            cidx = near[:, col]
            pc = points[np.minimum(cidx, n - 1)]  # n = "not found" (cannot happen with k=3 <= n)
            inside = ((pc - pa) * (pc - pb)).sum(1) < 0.0
            blocked |= inside & (cidx != a) & (cidx != b) & (cidx < n)
        ea, eb = a[~blocked], b[~blocked]
        t2 = time.perf_counter()
        info.update(gabriel_s=t2 - t1, core_s=t2 - t, core_cpu_s=time.process_time() - c)
        info["edges"] = int(len(ea))
        g = csr_matrix((np.ones(len(ea)), (ea, eb)), shape=(n, n))
        info["components"] = int(connected_components(g, directed=False)[0])
    else:
        raise SystemExit("unknown worker op " + op)
    np.save(out, np.minimum(ea, eb) * n + np.maximum(ea, eb))
    print(json.dumps(info))


# --------------------------------------------------------------------------- running


NON_CORE = re.compile(r"read|write|load|save|(^|_)io($|_)|total|wall", re.I)


def seconds_of(t):
    """{name: seconds} of a flat timings object (`*_ms`/`*ms` keys converted, `_seconds` -> `_s`)."""
    out = {}
    for key, v in (t or {}).items():
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            continue
        if key.endswith("ms"):
            out[key[:-2].rstrip("_") + "_s"] = v / 1000
        elif key.endswith("_seconds"):
            out[key[:-len("_seconds")] + "_s"] = float(v)
        else:
            out[key] = float(v)
    return out


def ours_core(report, wall):
    """Core time = the sum of pointweave's `stage_timings` (falling back to the non-read/write
    `timings`, then to the process wall time); knn_s and graph_s are its two stages."""
    top = seconds_of((report or {}).get("timings"))
    stages = seconds_of((report or {}).get("stage_timings"))
    core_stages = {k: v for k, v in stages.items() if not NON_CORE.search(k)} or \
        {k: v for k, v in top.items() if not NON_CORE.search(k)}
    res = {"timings": top, "stage_timings": stages}
    if not core_stages:
        res.update(core_s=wall, timing_source="process wall time")
        return res
    res.update(core_s=sum(core_stages.values()),
               timing_source="--json stage_timings" if stages else "--json timings")
    for k in ("knn_s", "graph_s"):
        if k in core_stages:
            res[k] = core_stages[k]
    return res


REPORT_KEYS = ("points", "k", "edges", "triangles", "components", "total_length", "candidate_components",
               "linking_edges", "candidate_edges", "open_fans", "collinear_fans", "consistent_triangles",
               "consistent_share")


# --------------------------------------------------------------------------- one round
def run_round(r, a, work, ops):
    """Runs every selected tool once; returns {op: result dict}."""
    res = {}
    T = a.threads
    pts = os.path.join(work, "points.ply")
    first = r == 0
    kinds = {"pw_mst": ("mst", a.k_mst), "pw_gabriel": ("gabriel", a.k_gabriel),
             "pw_cover": ("delaunay-cover", a.k_cover)}
    for op in ops:
        tag = "%s.r%d" % (op, r)
        waited = wait_idle(a.wait_idle) if a.wait_idle > 0 else None
        entry = {"load1_before": os.getloadavg()[0]}
        if waited is not None:
            entry["waited_for_idle_s"] = waited
        if op.startswith("scipy_"):
            k = a.k_mst if op == "scipy_mst" else a.k_gabriel
            out = os.path.join(work, op + (".edges.npy" if first else ".edges.r%d.npy" % r))
            cmd = [sys.executable, os.path.abspath(__file__), "--worker", op, pts, out, str(k), str(T)]
            so, se, tm = run_timed(cmd, work, tag, T, a.timeout)
            entry.update(process=tm)
            rep = last_json(so)
            if rep:
                entry.update(rep)
            if not first and os.path.exists(out):
                os.remove(out)
        else:
            kind, k = kinds[op]
            out = os.path.join(work, op + (".out.ply" if first else ".out.r%d.ply" % r))
            cmd = [a.pointweave, "graph", pts, "-o", out, "--kind", kind, "--k", str(k), "-j", str(T), "--json"]
            so, se, tm = run_timed(cmd, work, tag, T, a.timeout)
            entry.update(process=tm)
            rep = last_json(so)
            if "error" not in tm and tm.get("wall_s") is not None:
                entry.update(ours_core(rep, tm["wall_s"]))
                if rep is None:
                    entry["note"] = "no JSON report on stdout"
                else:
                    entry.update({x: rep[x] for x in REPORT_KEYS if x in rep})
            if first and op in ("pw_mst", "pw_gabriel") and "error" not in tm and os.path.exists(out):
                try:
                    _, keys = read_edges(out)
                    np.save(os.path.join(work, op + ".edges.npy"), keys)
                except Exception as e:  # noqa: BLE001 - report, do not abort the benchmark
                    entry["edges_read_error"] = str(e)
            if os.path.exists(out) and not (first and a.work):
                os.remove(out)
        res[op] = entry
        status = entry["process"].get("error") or entry["process"].get("timeout")
        print("  round %d %-14s core %s  wall %s  %s" % (
            r + 1, op, fmt(entry.get("core_s")), fmt(entry["process"].get("wall_s")),
            ("FAILED: " + str(status)[:200]) if status else ""), file=sys.stderr, flush=True)
    return res


# --------------------------------------------------------------------------- exactness
def exactness(rounds, work, points):
    """First-round comparison of the MST and Gabriel results (counts, lengths, edge sets)."""
    r0 = rounds[0] if rounds else {}
    ex = {}

    def load(op):
        p = os.path.join(work, op + ".edges.npy")
        return np.load(p) if os.path.exists(p) else None

    def edge_len(keys):
        n = len(points)
        return np.linalg.norm(points[keys // n] - points[keys % n], axis=1)

    pw, sp = r0.get("pw_mst", {}), r0.get("scipy_mst", {})
    if pw.get("edges") is not None or sp.get("edges") is not None:
        m = {"pointweave": {x: pw.get(x) for x in ("edges", "components", "total_length", "candidate_components",
                                                    "linking_edges")},
             "scipy": {x: sp.get(x) for x in ("edges", "components", "total_length", "candidate_components",
                                               "candidate_edges", "zero_length_pairs")}}
        if pw.get("total_length") and sp.get("total_length"):
            m["length_rel_diff"] = (sp["total_length"] - pw["total_length"]) / pw["total_length"]
        ka, kb = load("pw_mst"), load("scipy_mst")
        if ka is not None and kb is not None:
            only_pw, only_sp = np.setdiff1d(ka, kb), np.setdiff1d(kb, ka)
            m["edges_only_pointweave"] = int(len(only_pw))
            m["edges_only_scipy"] = int(len(only_sp))
            m["length_only_pointweave"] = float(edge_len(only_pw).sum())
            m["length_only_scipy"] = float(edge_len(only_sp).sum())
            m["pointweave_length_from_ply_f32"] = float(edge_len(ka).sum())
        ex["mst"] = m
    pw, sp = r0.get("pw_gabriel", {}), r0.get("scipy_gabriel", {})
    if pw.get("edges") is not None or sp.get("edges") is not None:
        g = {"pointweave": {x: pw.get(x) for x in ("candidate_edges", "edges", "components")},
             "scipy": {x: sp.get(x) for x in ("candidate_edges", "edges", "components", "zero_length_pairs")}}
        ka, kb = load("pw_gabriel"), load("scipy_gabriel")
        if ka is not None and kb is not None:
            g["edges_only_pointweave"] = int(len(np.setdiff1d(ka, kb)))
            g["edges_only_scipy"] = int(len(np.setdiff1d(kb, ka)))
            g["identical_edge_sets"] = bool(len(ka) == len(kb) and g["edges_only_pointweave"] == 0
                                            and g["edges_only_scipy"] == 0)
        g["candidate_counts_agree"] = pw.get("candidate_edges") == sp.get("candidate_edges")
        g["kept_counts_agree"] = pw.get("edges") == sp.get("edges")
        ex["gabriel"] = g
    return ex


# --------------------------------------------------------------------------- summary


# (row name, pointweave path, SciPy path); a ratio is SciPy / pointweave within each round.
ROWS = [
    ("EMST: kNN-16 + MST (core)", "pw_mst.core_s", "scipy_mst.core_s"),
    ("EMST: kNN (tree build + query)", "pw_mst.knn_s", "scipy_mst.knn_s"),
    ("EMST: spanning tree (SciPy: pairs + CSR + MST)", "pw_mst.graph_s", "scipy_mst.mst_s"),
    ("Gabriel of kNN-8 (core)", "pw_gabriel.core_s", "scipy_gabriel.core_s"),
    ("Gabriel: kNN (tree build + query)", "pw_gabriel.knn_s", "scipy_gabriel.knn_s"),
    ("Gabriel: pairs + test (SciPy: pairs, then midpoint queries)", "pw_gabriel.graph_s",
     "scipy_gabriel.gabriel_plus_graph_s"),
    ("Delaunay cover k=12 (core, no peer)", "pw_cover.core_s", None),
    ("Delaunay cover: kNN", "pw_cover.knn_s", None),
    ("Delaunay cover: normals + local Delaunay + cover", "pw_cover.graph_s", None),
]


def summarize(rounds):
    for rd in rounds:  # derived sums, within the round
        e = rd.get("scipy_gabriel")
        if e and e.get("gabriel_s") is not None and e.get("graph_s") is not None:
            e["gabriel_plus_graph_s"] = e["gabriel_s"] + e["graph_s"]
    s = {"rows": [], "process": {}}
    for name, ours, peer in ROWS:
        row = {"name": name, "pointweave": med([get(rd, ours) for rd in rounds])}
        if peer:
            row["scipy"] = med([get(rd, peer) for rd in rounds])
            rs = []
            for rd in rounds:
                p, o = get(rd, peer), get(rd, ours)
                rs.append(p / o if p is not None and o else None)
            row["ratios"] = rs
            row["ratio"] = med(rs)
        s["rows"].append(row)
    for op in OPS:
        s["process"][op] = {
            "wall_s": med([get(rd, op + ".process.wall_s") for rd in rounds]),
            "peak_rss_mb": med([get(rd, op + ".process.peak_rss_mb") for rd in rounds]),
            "cpu_per_wall": med([get(rd, op + ".process.cpu_per_wall") for rd in rounds]),
            "core_cpu_per_wall": med([rd[op]["core_cpu_s"] / rd[op]["core_s"] for rd in rounds
                                      if rd.get(op, {}).get("core_cpu_s") and rd[op].get("core_s")])}
    return s


def markdown(meta, s, rounds, ex):
    L = ["| | |", "|---|---|"]
    for key in ("machine", "date", "commit", "input", "points", "k", "threads", "runs", "load"):
        L.append("| %s | %s |" % (key, meta.get(key)))
    L += ["", "| operation | pointweave s | SciPy s | SciPy / pointweave | per-round ratios |", "|---|---|---|---|---|"]
    for row in s["rows"]:
        L.append("| %s | %s | %s | %s | %s |" % (
            row["name"], fmt(row["pointweave"]), fmt(row.get("scipy")),
            ("%.2f" % row["ratio"]) if row.get("ratio") else "—",
            ", ".join("%.2f" % x if x else "—" for x in row.get("ratios", [])) or "—"))
    L.append("")
    m = ex.get("mst")
    if m:
        pw, sp = m["pointweave"], m["scipy"]
        t = ("EMST exactness (round 1): pointweave total length %s, %s edges, %s component(s) (candidate graph: %s "
             "component(s), %s linking edge(s)); SciPy kNN-graph MST %s, %s edges, %s component(s)" % (
                 "%.6f" % pw["total_length"] if pw.get("total_length") is not None else "—", pw.get("edges"),
                 pw.get("components"), pw.get("candidate_components"), pw.get("linking_edges"),
                 "%.6f" % sp["total_length"] if sp.get("total_length") is not None else "—", sp.get("edges"),
                 sp.get("components")))
        if m.get("length_rel_diff") is not None:
            t += "; relative length difference (SciPy − pw) / pw = %.2e" % m["length_rel_diff"]
        if m.get("edges_only_pointweave") is not None:
            t += "; edges only in pointweave's tree: %d (length %.6f), only in SciPy's: %d (length %.6f)" % (
                m["edges_only_pointweave"], m["length_only_pointweave"], m["edges_only_scipy"],
                m["length_only_scipy"])
        L.append(t + ".")
        L.append("")
    g = ex.get("gabriel")
    if g:
        pw, sp = g["pointweave"], g["scipy"]
        t = ("Gabriel exactness (round 1): candidate kNN-8 edges pointweave %s / SciPy %s; kept edges pointweave %s "
             "/ SciPy %s (%s); components %s / %s" % (
                 pw.get("candidate_edges"), sp.get("candidate_edges"), pw.get("edges"), sp.get("edges"),
                 "agree" if g["kept_counts_agree"] else "DIFFER", pw.get("components"), sp.get("components")))
        if g.get("identical_edge_sets") is not None:
            t += "; edge sets %s (only pointweave %d, only SciPy %d)" % (
                "identical" if g["identical_edge_sets"] else "differ", g["edges_only_pointweave"],
                g["edges_only_scipy"])
        L.append(t + ".")
        L.append("")
    cov = rounds[0].get("pw_cover") if rounds else None
    if cov and cov.get("triangles") is not None:
        L.append("Delaunay cover (round 1): %s triangles, %s edges, %s component(s), open fans %s, collinear fans %s, "
                 "consistent triangles %s (share %s)." % (
                     cov.get("triangles"), cov.get("edges"), cov.get("components"), cov.get("open_fans"),
                     cov.get("collinear_fans"), cov.get("consistent_triangles"),
                     "%.4f" % cov["consistent_share"] if cov.get("consistent_share") is not None else "—"))
        L.append("")
    L += ["Whole processes (median wall time incl. start-up, reading and writing; peak RSS; CPU time / wall of "
          "the whole process and, for SciPy, of the core calls alone):", "",
          "| process | wall s | peak RSS MB | CPU/wall | core CPU/wall |", "|---|---|---|---|---|"]
    names = {"pw_mst": "pointweave graph --kind mst", "scipy_mst": "python3 + SciPy kNN-graph MST",
             "pw_gabriel": "pointweave graph --kind gabriel", "scipy_gabriel": "python3 + SciPy Gabriel",
             "pw_cover": "pointweave graph --kind delaunay-cover"}
    for op in OPS:
        p = s["process"][op]
        if p["wall_s"] is None:
            continue
        cc = p.get("core_cpu_per_wall")
        L.append("| %s | %s | %.0f | %.2f | %s |" % (names[op], fmt(p["wall_s"]), p["peak_rss_mb"] or 0,
                                                     p["cpu_per_wall"] or 0, ("%.2f" % cc) if cc else "—"))
    oc = [(get(e, "process.others_cores"), op, i + 1) for i, rd in enumerate(rounds) for op, e in rd.items()
          if get(e, "process.others_cores") is not None]
    if oc:
        shared = sorted([x for x in oc if x[0] > 0.1], key=lambda x: -x[0])
        L += ["", "Other processes during the runs (machine busy CPU minus the run's own, in cores): median %.2f, "
              "max %.2f; runs above 0.1 core: %s." % (
                  statistics.median([x[0] for x in oc]), max(x[0] for x in oc),
                  ", ".join("%s r%d (%.2f)" % (op, r, v) for v, op, r in shared) if shared else "none")]
    fails = sorted({op for rd in rounds for op, e in rd.items()
                    if e.get("process", {}).get("error") or e.get("process", {}).get("timeout")})
    if fails:
        L += ["", "Failed runs: " + ", ".join(fails) + " (see the JSON for the messages)."]
    return "\n".join(L) + "\n"


# --------------------------------------------------------------------------- machine


# --------------------------------------------------------------------------- main
def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        return worker(sys.argv[2:])
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--k-mst", type=int, default=16)
    ap.add_argument("--k-gabriel", type=int, default=8)
    ap.add_argument("--k-cover", type=int, default=12)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="results.json")
    ap.add_argument("--markdown")
    ap.add_argument("--work", help="scratch folder (default: a temporary folder, removed afterwards)")
    ap.add_argument("--pointweave", default=os.path.join(REPO, "target/release/pointweave"))
    ap.add_argument("--source", default=REPO, help="git checkout the pointweave binary was built from "
                                                   "(for the commit in the report; default: this repo)")
    ap.add_argument("--only", help="comma-separated subset of " + ",".join(OPS))
    ap.add_argument("--timeout", type=int, default=1800, help="seconds per process")
    ap.add_argument("--wait-idle", type=float, default=0, metavar="SECONDS",
                    help="before each run, wait up to SECONDS for the machine to be idle (shared machines)")
    a = ap.parse_args()
    ops = OPS if not a.only else [o for o in OPS if o in a.only.split(",")]
    for tool in ("/usr/bin/time", a.pointweave if any(o.startswith("pw_") for o in ops) else None):
        if tool and not os.path.exists(tool):
            raise SystemExit("missing %s (build with: cargo build --release -p pointweave-cli)" % tool)
    work = a.work or tempfile.mkdtemp(prefix="compare_graph.")
    os.makedirs(work, exist_ok=True)
    t = time.time()
    points = read_points(a.file)
    write_points_ply(os.path.join(work, "points.ply"), points)
    points = read_points(os.path.join(work, "points.ply"))  # the f32 values every tool sees
    print("prepared %d points in %s (%.1f s)" % (len(points), work, time.time() - t), file=sys.stderr)
    meta = {
        "machine": machine_info(),
        "date": datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "commit": commit_info(a.source),
        "input": os.path.abspath(a.file),
        "points": len(points),
        "k": "EMST %d, Gabriel %d, Delaunay cover %d" % (a.k_mst, a.k_gabriel, a.k_cover),
        "threads": a.threads,
        "runs": a.runs,
        "load": "load average before: %s" % " ".join("%.1f" % x for x in os.getloadavg()),
        "pointweave": {"binary": os.path.abspath(a.pointweave), "source": os.path.abspath(a.source),
                       "version": sh("%s --version" % a.pointweave)},
        "versions": {"scipy": sh("%s -c 'import scipy; print(scipy.__version__)'" % sys.executable),
                     "numpy": np.__version__, "rustc": sh("rustc --version"), "python": platform.python_version()},
        "thread_setting": "OMP_NUM_THREADS=RAYON_NUM_THREADS=%d, OMP_WAIT_POLICY=PASSIVE for every process; "
                          "pointweave -j %d, SciPy cKDTree.query(workers=%d) (cKDTree build and "
                          "minimum_spanning_tree are single-threaded); no taskset" % (a.threads, a.threads, a.threads),
    }
    rounds = []
    for r in range(a.runs):
        rounds.append(run_round(r, a, work, ops))
    meta["load"] += ", after: %s" % " ".join("%.1f" % x for x in os.getloadavg())
    s = summarize(rounds)
    ex = exactness(rounds, work, points)
    md = markdown(meta, s, rounds, ex)
    with open(a.out, "w") as fh:
        json.dump({"meta": meta, "summary": s, "exactness": ex, "rounds": rounds}, fh, indent=1)
    if a.markdown:
        with open(a.markdown, "w") as fh:
            fh.write(md)
    print(md)
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
