#!/usr/bin/env python3
"""Compare `pointweave param` (convex combination maps of disc meshes) with CGAL 5.5's
Surface_mesh_parameterization (the shared peer program `cgal_param`).

    compare_param.py [--data /work/data] [--meshes a,b,...] [--threads 2] [--out results.json]
                     [--markdown table.md] [--work DIR] [--pointweave BIN] [--cgal-param BIN]
                     [--source REPO] [--big-base NAME] [--big LEVELS:METHODS[:RUNS] ...]
                     [--no-big] [--no-agreement] [--no-reorient] [--keep]
                     [--timeout 1800] [--wait-idle SECONDS]

Two parts:

1. Agreement (one round) on the disc meshes of DATASETS.md (DATA/cgal/data/meshes/NAME.off).
   For every mesh and every pair where the two definitions coincide, both with a circle border,
   boundary vertex k at angle 2*pi*(cumulative chord length)/(total):
     - pointweave `--weights tutte`       vs CGAL Barycentric_mapping (w_ij = 1)
     - pointweave `--weights mean-value`  vs CGAL Mean_value_coordinates (Floater's tan(a/2)/|e|)
     - pointweave `--weights cotangent --allow-negative` vs CGAL Discrete_conformal_map (with a fixed
       border CGAL's DCP *is* the discrete harmonic map: w_ij = cot a_ij + cot b_ij, unclamped,
       see CGAL/Weights/cotangent_weights.h; negative weights are kept)
   CGAL writes u,v in [0,1] (circle of radius 0.5 about (0.5,0.5)); pointweave writes the unit
   circle about the origin. CGAL's coordinates are mapped to the unit circle by (uv - 0.5) / 0.5,
   so every distance below is relative to the border radius. The two maps may start their borders
   at different vertices (CGAL: the source of the halfedge PMP::longest_border returns) and may run
   round the circle in different senses, so the rotation or reflection z -> a z or z -> a conj(z)
   (|a| = 1) that best fits CGAL's border vertices onto pointweave's (least squares) is found and
   applied to every CGAL vertex; the report says which was needed, the angle, and at which vertex
   each tool put angle 0 (observed on all 11 meshes: CGAL starts at the second vertex b of the first
   border edge a->b of the first face in file order, i.e. the source of the first border halfedge
   Surface_mesh creates; pointweave at the tail of the boundary edge with the smallest (min, max)
   vertex pair; both then run counter-clockwise with the faces, so a rotation always suffices and
   CGAL's uv triangles keep the faces' orientation). Then max and RMS |uv_pw - uv_cgal| over all vertices (and over border and
   interior vertices separately). Flipped triangles: pointweave's own `flipped_triangles` and, for
   both outputs, a recount here (signed uv area of every input face, against the sign of the total
   area). Target: max <= 1e-6.
   Vertex order: both tools keep the input order; the script checks the `v` lines of each OBJ
   against the input positions (and matches by nearest position if they differ).

2. Timing on a large disc: NAME = --big-base (default poly2x^2+y^2-0.062500, a 33 x 33 height
   field grid) subdivided LEVELS times (each --big LEVELS:METHODS[:RUNS]) by 1-to-4 midpoint subdivision in numpy (vertices of
   the previous level first, then the edge midpoints in sorted edge order; orientation kept), written
   once as OFF (%.17g) to WORK/big/. Level 5 gives 1,050,625 vertices (level 4: 263,169). For
   RUNS rounds, every method of METHODS (tutte, mean-value) is run by both tools, each a fresh process
   under `/usr/bin/time -v`: pointweave `param big.off -o out.obj --weights W -j T --json` and
   `cgal_param big.off out.obj --method tutte|mvc`. Whole-process wall time (start-up, reading the
   OFF, the map, writing the OBJ), peak RSS and CPU/wall from GNU time; core times: pointweave's
   `timings` boundary + rings + map (its `solver.seconds` and iterations are kept too), CGAL's
   `total_s` (border + system assembly + both solves; not reading or writing). Ratios CGAL /
   pointweave are computed within a round, then the median taken. --wait-idle applies here only. The uv of the first round are
   compared as in part 1.
   Solvers: pointweave BiCGSTAB (Jacobi) to relative residual 1e-12, one matrix for u and v, -j T
   threads. CGAL: Eigen BiCGSTAB with its default diagonal preconditioner and default tolerance
   (machine epsilon, on Eigen's recurrence residual), u and v solved one after the other,
   single-threaded (the peer build has no OpenMP; TBB is linked but not used by this code path).

Observed (2-core machine, 2026-12): agreement 1e-11..2e-10 on the DATASETS.md discs (border 1.3e-12, the
12 digits of CGAL's OBJ), 1.8e-9 at 1M vertices; at 1M, pointweave tutte 402 s wall, CGAL 646 s (one
round; about 1 core of other load throughout). A run with --big 5:tutte --big 4:tutte,mean-value:2 took
32 min; the agreement part alone 11 s.

Every process gets OMP_NUM_THREADS=RAYON_NUM_THREADS=T and OMP_WAIT_POLICY=PASSIVE. On a shared
machine --wait-idle S waits (up to S seconds) before every timed run until no other process uses
CPU; each run records `others_cores` (machine busy CPU time minus the run's own, per wall second).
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

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
PEERS = "/work/shared/peers"

DISC_MESHES = ["cylinder_locally_refined", "mushroom", "three_peaks", "cylinder", "poly2x^2+y^2-0.062500",
               "plane", "patch-01", "mesh_with_border", "oblong-shuffled", "patch-30", "patch-20", "nefertiti"]
# (pair id, pointweave arguments, cgal_param method)
PAIRS = [
    ("tutte", ["--weights", "tutte"], "tutte"),
    ("mean-value", ["--weights", "mean-value"], "mvc"),
    ("cotangent", ["--weights", "cotangent", "--allow-negative"], "dcp"),
]
PAIR_NAMES = {"tutte": "tutte vs CGAL Tutte (barycentric)", "mean-value": "mean-value vs CGAL MVC",
              "cotangent": "cotangent --allow-negative vs CGAL DCP"}
CGAL_METHOD = {p: c for p, _, c in PAIRS}
PW_ARGS = {p: a for p, a, _ in PAIRS}
TOL = 1e-6


# --------------------------------------------------------------------------- mesh I/O
def read_off(path):
    """OFF -> (V float64 (n,3), F int64 (m,3)); polygons fan-triangulated, comments skipped."""
    with open(path, "rb") as fh:
        data = fh.read()
    toks = []
    lines = data.split(b"\n")
    # header tokens (skip comment lines), then the numeric body parsed in bulk
    i = 0
    header = []
    while len(header) < 4 and i < len(lines):
        line = lines[i].split(b"#", 1)[0].strip()
        i += 1
        if line:
            header.extend(line.split())
    if header[0].upper().endswith(b"OFF"):
        kw = header.pop(0)
        if kw.upper() not in (b"OFF", b"COFF", b"NOFF", b"CNOFF", b"NCOFF"):  # x y z come first in all
            raise ValueError("unsupported OFF variant %r: %s" % (kw, path))
    nv, nf = int(header[0]), int(header[1])
    body = [l.split(b"#", 1)[0] for l in lines[i:]]
    body = [l for l in body if l.strip()]
    V = np.array(b" ".join(body[:nv]).split(), dtype=np.float64).reshape(nv, -1)[:, :3]
    fl = body[nv:nv + nf]
    try:
        B = np.array(b" ".join(fl).split(), dtype=np.int64).reshape(nf, -1)
        if not (B[:, 0] == 3).all():
            raise ValueError
        F = B[:, 1:4]
    except ValueError:
        toks = []
        for l in fl:
            a = [int(x) for x in l.split()]
            n = a[0]
            toks.extend((a[1], a[1 + k], a[2 + k]) for k in range(1, n - 1))
        F = np.array(toks, dtype=np.int64).reshape(-1, 3)
    return V, F


def write_off(path, V, F):
    tmp = path + ".part"
    with open(tmp, "w") as fh:
        fh.write("OFF\n%d %d 0\n" % (len(V), len(F)))
        np.savetxt(fh, V, fmt="%.17g")
        np.savetxt(fh, np.hstack([np.full((len(F), 1), 3), F]), fmt="%d")
    os.replace(tmp, path)


def read_obj_uv(path):
    """OBJ with one vt per vertex -> (V, UV, F) (F from the vertex indices of `f` lines)."""
    with open(path, "rb") as fh:
        lines = fh.read().split(b"\n")
    v = [l[2:] for l in lines if l.startswith(b"v ")]
    vt = [l[3:] for l in lines if l.startswith(b"vt ")]
    f = [l[2:] for l in lines if l.startswith(b"f ")]
    V = np.array(b" ".join(v).split(), dtype=np.float64).reshape(len(v), -1)[:, :3]
    UV = np.array(b" ".join(vt).split(), dtype=np.float64).reshape(len(vt), -1)[:, :2]
    F = None
    if f:
        vid = [[int(t.split(b"/")[0]) for t in l.split()] for l in f[:1]]
        if len(vid[0]) == 3:
            A = np.array(b" ".join(f).replace(b"/", b" ").split(), dtype=np.int64)
            per = len(f[0].replace(b"/", b" ").split())
            A = A.reshape(len(f), per)
            F = A[:, ::per // 3] - 1
    return V, UV, F


def subdivide(V, F):
    """One 1-to-4 midpoint subdivision: old vertices first, then one midpoint per edge (sorted by
    edge key); each triangle (a,b,c) -> (a,ab,ca), (b,bc,ab), (c,ca,bc), (ab,bc,ca)."""
    n = len(V)
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])
    uk, inv = np.unique(key, return_inverse=True)
    a, b = uk // n, uk % n
    Vn = np.vstack([V, 0.5 * (V[a] + V[b])])
    ab, bc, ca = n + inv.reshape(3, -1)
    A, B, C = F.T
    Fn = np.concatenate([np.stack([A, ab, ca], 1), np.stack([B, bc, ab], 1), np.stack([C, ca, bc], 1),
                         np.stack([ab, bc, ca], 1)])
    return Vn, Fn


# --------------------------------------------------------------------------- topology / geometry
def boundary_loops(F, n):
    """Boundary loops as vertex lists in the faces' orientation (interior on the left): the directed
    edges a->b of the faces whose reverse b->a is not a face edge. Also returns whether the faces are
    consistently oriented (no directed edge used twice)."""
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]).astype(np.int64)
    key = e[:, 0] * n + e[:, 1]
    consistent = len(np.unique(key)) == len(key)
    rev = e[:, 1] * n + e[:, 0]
    bnd = e[~np.isin(key, rev)]
    nxt = {}
    pinched = False
    for a, b in bnd:
        if a in nxt:
            pinched = True
        nxt[int(a)] = int(b)
    loops, seen = [], set()
    for s in list(nxt):
        if s in seen:
            continue
        loop, v = [], s
        while v not in seen and v in nxt:
            seen.add(v)
            loop.append(v)
            v = nxt[v]
        loops.append(loop)
    return loops, consistent, pinched


def orient_faces(F, n):
    """Consistently re-oriented copy of F (BFS over edge-adjacent faces, first face of every component
    kept as stored); None if the surface is not orientable or not edge-manifold."""
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]).astype(np.int64)
    key = np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])
    faces_of = {}
    for i, k in enumerate(key):
        faces_of.setdefault(int(k), []).append(i % len(F))
    if any(len(v) > 2 for v in faces_of.values()):
        return None
    G = F.copy()
    done = np.zeros(len(F), bool)

    def directed(f):
        a, b, c = G[f]
        return {(a, b), (b, c), (c, a)}
    for s in range(len(F)):
        if done[s]:
            continue
        done[s] = True
        stack = [s]
        while stack:
            f = stack.pop()
            df = directed(f)
            a, b, c = G[f]
            for u, v in ((a, b), (b, c), (c, a)):
                for g in faces_of[int(min(u, v) * n + max(u, v))]:
                    if g == f:
                        continue
                    if (u, v) in directed(g):  # same direction: g must be flipped
                        if done[g]:
                            return None
                        G[g] = G[g][::-1]
                    elif done[g] and (v, u) not in directed(g):
                        return None
                    if not done[g]:
                        done[g] = True
                        stack.append(g)
            del df
    return G


def signed_areas(UV, F):
    a, b, c = UV[F[:, 0]], UV[F[:, 1]], UV[F[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def flip_count(UV, F):
    """Faces whose signed uv area has the sign opposite to the total (orientation of the map);
    zero-area faces separately."""
    A = signed_areas(UV, F)
    tot = A.sum()
    s = 1.0 if tot >= 0 else -1.0
    return {"flipped": int((A * s < 0).sum()), "zero_area": int((A == 0).sum()),
            "orientation": "counter-clockwise" if tot >= 0 else "clockwise (mirrored)"}


def direction_along(loop, Z):
    """+1 if the angle of Z increases along the loop order (counter-clockwise with the faces)."""
    ang = np.angle(Z[loop])
    d = np.angle(np.exp(1j * (np.roll(ang, -1) - ang)))
    return 1 if d.sum() > 0 else -1


def start_vertex(loop, Z):
    """The border vertex placed at angle 0 (nearest to (1, 0))."""
    L = np.asarray(loop)
    return int(L[np.argmin(np.abs(Z[L] - 1.0))])


def align(Zp, Zc, loop):
    """Best rotation z -> a z or reflection z -> a conj(z), |a| = 1, taking CGAL's border vertices
    onto pointweave's (least squares over the border). Returns (mapped Zc, info)."""
    L = np.asarray(loop)
    zp, zc = Zp[L], Zc[L]
    out = {}
    best = None
    for refl in (False, True):
        w = np.conj(zc) if refl else zc
        s = np.sum(zp * np.conj(w))
        a = s / abs(s) if abs(s) > 0 else 1.0
        res = float(np.max(np.abs(zp - a * w)))
        out["border_residual_" + ("reflection" if refl else "rotation")] = res
        if best is None or res < best[0]:
            best = (res, refl, a)
    res, refl, a = best
    mapped = a * (np.conj(Zc) if refl else Zc)
    out.update(reflection=bool(refl), rotation_deg=float(np.degrees(np.angle(a))),
               border_max_before=float(np.max(np.abs(zp - zc))))
    return mapped, out


def compare_uv(V, F, loop, pw_uv, cg_uv, pw_V=None, cg_V=None):
    """Agreement of pointweave's (unit circle) and CGAL's ([0,1]^2, radius 0.5) coordinates."""
    n = len(V)
    r = {}
    Zp = pw_uv[:, 0] + 1j * pw_uv[:, 1]
    Zc = (cg_uv[:, 0] - 0.5) / 0.5 + 1j * (cg_uv[:, 1] - 0.5) / 0.5
    L = np.asarray(loop)
    r["border_radius_error_pw"] = float(np.max(np.abs(np.abs(Zp[L]) - 1)))
    r["border_radius_error_cgal"] = float(np.max(np.abs(np.abs(Zc[L]) - 1)))
    r["start_vertex_pw"] = start_vertex(loop, Zp)
    r["start_vertex_cgal"] = start_vertex(loop, Zc)
    r["direction_pw"] = "ccw" if direction_along(loop, Zp) > 0 else "cw"
    r["direction_cgal"] = "ccw" if direction_along(loop, Zc) > 0 else "cw"
    Zm, info = align(Zp, Zc, loop)
    r.update(info)
    d = np.abs(Zp - Zm)
    interior = np.ones(n, bool)
    interior[L] = False
    r["max"] = float(d.max())
    r["rms"] = float(np.sqrt(np.mean(d ** 2)))
    r["max_border"] = float(d[L].max())
    r["max_interior"] = float(d[interior].max()) if interior.any() else 0.0
    r["rms_interior"] = float(np.sqrt(np.mean(d[interior] ** 2))) if interior.any() else 0.0
    r["worst_vertex"] = int(np.argmax(d))
    r["meets_1e-6"] = bool(r["max"] <= TOL)
    return r


def vertex_map(V, outV, name, notes):
    """Index array mapping input vertices to the output's rows (identity if the order is kept)."""
    diag = float(np.linalg.norm(V.max(0) - V.min(0))) or 1.0
    if len(outV) == len(V):
        dmax = float(np.max(np.abs(outV - V)))
        if dmax <= 1e-9 * diag + 1e-12 * np.abs(V).max():
            return np.arange(len(V))
        if dmax <= 1e-6 * diag:  # printed with fewer digits, same order
            return np.arange(len(V))
    from scipy.spatial import cKDTree
    d, idx = cKDTree(outV).query(V)
    notes.append("%s: output vertices are not the input vertices in input order (%d vs %d); matched by "
                 "nearest position (max distance %.3g)" % (name, len(outV), len(V), float(d.max())))
    return idx


# --------------------------------------------------------------------------- running


def run_pw(a, mesh, out, pair, work, tag):
    cmd = [a.pointweave, "param", mesh, "-o", out] + PW_ARGS[pair] + \
          ["--border", "circle", "--spacing", "chord", "--json", "-j", str(a.threads)]
    so, se, tm = run_timed(cmd, work, tag, a.threads, a.timeout)
    e = {"tool": "pointweave", "cmd": " ".join(cmd), "process": tm}
    rep = last_json(so)
    if rep:
        t = rep.get("timings") or {}
        e["report"] = {k: rep.get(k) for k in ("vertices", "triangles", "boundary_vertices", "flipped_triangles",
                                                "negative_weights", "weights", "solver", "timings",
                                                "max_angle_error_degrees", "mean_angle_error_degrees",
                                                "max_log2_area_ratio", "mean_log2_area_ratio") if k in rep}
        core = [t.get(k) for k in ("boundary", "rings", "map")]
        if all(isinstance(x, (int, float)) for x in core):
            e["core_s"] = float(sum(core))
        s = rep.get("solver") or {}
        e["solver_s"] = s.get("seconds")
        it = s.get("iterations")
        e["iterations"] = it if isinstance(it, list) else [it]
        e["read_s"], e["write_s"] = t.get("read"), t.get("write")
    elif "error" not in tm:
        e["note"] = "no JSON report on stdout"
    return e


def run_cgal(a, mesh, out, method, work, tag):
    cmd = [a.cgal_param, mesh, out, "--method", method, "--border", "circle"]
    so, se, tm = run_timed(cmd, work, tag, a.threads, a.timeout)
    e = {"tool": "cgal", "cmd": " ".join(cmd), "process": tm}
    rep = last_json(se)
    if rep:
        e["report"] = rep
        if rep.get("total_s") is not None:
            e["core_s"] = float(rep["total_s"])
        if rep.get("error") not in (None, "Success") and "error" not in tm:
            tm["error"] = "CGAL: " + str(rep.get("error"))
    return e


def status(e):
    p = e.get("process", {})
    return p.get("error") or ("timeout" if p.get("timeout") else None)


# --------------------------------------------------------------------------- part 1
def agreement_mesh(a, name, path, work):
    """All pairs for one mesh; returns a dict."""
    res = {"mesh": name, "file": path, "pairs": {}, "notes": []}
    V, F = read_off(path)
    res["vertices"], res["triangles"] = len(V), len(F)
    loops, consistent, pinched = boundary_loops(F, len(V))
    res["boundary_loops"] = len(loops)
    res["consistently_oriented"] = consistent
    res["border_vertices"] = len(loops[0]) if len(loops) == 1 else None
    if not consistent:
        res["notes"].append("faces not consistently oriented (%d directed edges used twice); boundary loops "
                            "not defined" % (len(F) * 3 - len(np.unique(
                                np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]) @ np.array([len(V), 1])))))
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", name)
    for pair, _, cm in PAIRS:
        tagp, tagc = "%s.pw_%s" % (safe, pair), "%s.cgal_%s" % (safe, cm)
        outp, outc = os.path.join(work, tagp + ".obj"), os.path.join(work, tagc + ".obj")
        ep = run_pw(a, path, outp, pair, work, tagp)
        ec = run_cgal(a, path, outc, cm, work, tagc)
        r = {"pointweave": ep, "cgal": ec}
        if not status(ep) and os.path.exists(outp):
            pV, puv, _ = read_obj_uv(outp)
            ip = vertex_map(V, pV, "pointweave", res["notes"])
            pw_uv = puv[ip]
            r["flips_pw_recount"] = flip_count(pw_uv, F)
        if not status(ec) and os.path.exists(outc):
            cV, cuv, _ = read_obj_uv(outc)
            ic = vertex_map(V, cV, "cgal", res["notes"])
            cg_uv = cuv[ic]
            r["flips_cgal"] = flip_count(cg_uv, F)
        if "flips_pw_recount" in r and "flips_cgal" in r and len(loops) == 1:
            r["agreement"] = compare_uv(V, F, loops[0], pw_uv, cg_uv)
        res["pairs"][pair] = r
        print("  %-26s %-10s pw %s  cgal %s  %s" % (
            name, pair, status(ep) and "FAILED" or fmt(ep["process"].get("wall_s")),
            status(ec) and "FAILED" or fmt(ec["process"].get("wall_s")),
            ("max %.2e rms %.2e %s rot %.2f°" % (r["agreement"]["max"], r["agreement"]["rms"],
                                                 "refl" if r["agreement"]["reflection"] else "",
                                                 r["agreement"]["rotation_deg"])) if "agreement" in r else
            ((status(ep) or "")[:120] + " | " + (status(ec) or "")[:120])), file=sys.stderr, flush=True)
        for f in (outp, outc):
            if os.path.exists(f) and not a.keep:
                os.remove(f)
    return res


# --------------------------------------------------------------------------- part 2
def make_big(a, work, levels):
    path0 = os.path.join(a.data, "cgal/data/meshes", a.big_base + ".off")
    d = os.path.join(work, "big")
    os.makedirs(d, exist_ok=True)
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", a.big_base)
    out = os.path.join(d, "%s_L%d.off" % (safe, levels))
    V, F = read_off(path0)
    info = {"base": path0, "base_vertices": len(V), "base_triangles": len(F), "levels": levels, "file": out}
    if os.path.exists(out):
        with open(out) as fh:
            fh.readline()
            nv, nf = map(int, fh.readline().split()[:2])
        info.update(vertices=nv, triangles=nf, reused=True)
        return info
    t = time.time()
    for _ in range(levels):
        V, F = subdivide(V, F)
    t1 = time.time()
    write_off(out, V, F)
    info.update(vertices=len(V), triangles=len(F), subdivide_s=t1 - t, write_s=time.time() - t1, reused=False)
    return info


BIG_OPS = {"tutte": ("pw_tutte", "cgal_tutte"), "mean-value": ("pw_mean-value", "cgal_mvc")}


def big_rounds(a, work, big, methods, runs):
    rounds = []
    L = big["levels"]
    for r in range(runs):
        rd = {}
        for m in methods:
            for tool in ("pw", "cgal"):
                tag = "big.L%d.%s_%s.r%d" % (L, tool, m, r)
                out = os.path.join(work, tag + ".obj")
                waited = wait_idle(a.wait_idle) if a.wait_idle > 0 else None
                la = os.getloadavg()[0]
                e = run_pw(a, big["file"], out, m, work, tag) if tool == "pw" else \
                    run_cgal(a, big["file"], out, CGAL_METHOD[m], work, tag)
                e["load1_before"] = la
                if waited is not None:
                    e["waited_for_idle_s"] = waited
                rd["%s_%s" % (tool, m)] = e
                print("  big L%d round %d %-16s core %s  wall %s  %s" % (
                    L, r + 1, tool + "_" + m, fmt(e.get("core_s")), fmt(e["process"].get("wall_s")),
                    ("FAILED: " + str(status(e))[:200]) if status(e) else ""), file=sys.stderr, flush=True)
                if not (r == 0 and not status(e)) and os.path.exists(out):
                    os.remove(out)
        rounds.append(rd)
    # uv agreement of the first round
    agree = {}
    V = F = loops = None
    for m in methods:
        op, oc = (os.path.join(work, "big.L%d.%s_%s.r0.obj" % (L, t, m)) for t in ("pw", "cgal"))
        if os.path.exists(op) and os.path.exists(oc):
            if V is None:
                V, F = read_off(big["file"])
                loops, _, _ = boundary_loops(F, len(V))
            notes = []
            pV, puv, _ = read_obj_uv(op)
            cV, cuv, _ = read_obj_uv(oc)
            pw_uv, cg_uv = puv[vertex_map(V, pV, "pointweave", notes)], cuv[vertex_map(V, cV, "cgal", notes)]
            agree[m] = compare_uv(V, F, loops[0], pw_uv, cg_uv)
            agree[m]["flips_pw_recount"] = flip_count(pw_uv, F)
            agree[m]["flips_cgal"] = flip_count(cg_uv, F)
            agree[m]["notes"] = notes
        for f in (op, oc):
            if os.path.exists(f) and not a.keep:
                os.remove(f)
    return rounds, agree


# --------------------------------------------------------------------------- summary


def big_summary(rounds, methods):
    rows = []
    for m in methods:
        pw, cg = "pw_" + m, "cgal_" + m
        for what, key in (("core", "core_s"), ("whole process wall", "process.wall_s")):
            ps = [get(rd, pw + "." + key) for rd in rounds]
            cs = [get(rd, cg + "." + key) for rd in rounds]
            rs = [c / p if c is not None and p else None for p, c in zip(ps, cs)]
            rows.append({"name": "%s: %s" % (m, what), "pointweave": med(ps), "cgal": med(cs), "ratios": rs,
                         "ratio": med(rs)})
    proc = {}
    for rd in rounds:
        for op, e in rd.items():
            proc.setdefault(op, []).append(e)
    pr = {}
    for op, es in proc.items():
        pr[op] = {"wall_s": med([get(e, "process.wall_s") for e in es]),
                  "peak_rss_mb": med([get(e, "process.peak_rss_mb") for e in es]),
                  "cpu_per_wall": med([get(e, "process.cpu_per_wall") for e in es]),
                  "core_s": med([e.get("core_s") for e in es]),
                  "solver_s": med([e.get("solver_s") for e in es]),
                  "read_s": med([e.get("read_s") for e in es]),
                  "write_s": med([e.get("write_s") for e in es]),
                  "iterations": es[0].get("iterations"),
                  "others_cores": [get(e, "process.others_cores") for e in es]}
    return {"rows": rows, "process": pr}


def e_(x):
    return "—" if x is None else "%.1e" % x


def big_markdown(cfg):
    big, bsum, bagree = cfg, cfg["summary"], cfg["agreement"]
    L = ["### Timing on a large disc (%d vertices)" % big["vertices"], "",
          "Input: %s subdivided %d times (1-to-4 midpoint) = %d vertices, %d triangles (%s). "
          "Core: pointweave timings boundary + rings + map; CGAL total_s (border + system + solves). "
          "Ratios CGAL / pointweave within each round, then the median." % (
              os.path.basename(big["base"]), big["levels"], big["vertices"], big["triangles"],
              os.path.basename(big["file"])), "",
          "| operation | pointweave s | CGAL s | CGAL / pointweave | per-round ratios |", "|---|---:|---:|---:|---|"]
    for row in bsum["rows"]:
        L.append("| %s | %s | %s | %s | %s |" % (
            row["name"], fmt(row["pointweave"]), fmt(row["cgal"]),
            ("%.2f" % row["ratio"]) if row.get("ratio") else "—",
            ", ".join("%.2f" % x if x else "—" for x in row["ratios"]) or "—"))
    L += ["", "| process | wall s | core s | solver s | iterations (u, v) | read s | write s | peak RSS MB | "
              "CPU/wall | other processes (cores) |", "|---|---:|---:|---:|---|---:|---:|---:|---:|---|"]
    for op, p in bsum["process"].items():
        L.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            op, fmt(p["wall_s"]), fmt(p["core_s"]), fmt(p["solver_s"]),
            ", ".join(str(x) for x in p["iterations"]) if p.get("iterations") and p["iterations"][0] is not None
            else "—", fmt(p["read_s"]), fmt(p["write_s"]),
            "%.0f" % p["peak_rss_mb"] if p["peak_rss_mb"] else "—",
            "%.2f" % p["cpu_per_wall"] if p["cpu_per_wall"] else "—",
            ", ".join("%.2f" % x if x is not None else "—" for x in p["others_cores"])))
    if bagree:
        L.append("")
        for m, ag in bagree.items():
            L.append("Large disc, %s (round 1): max %s, RMS %s relative to the border radius (%s %.3f°; "
                     "flipped pointweave %d, CGAL %d)." % (
                         m, e_(ag["max"]), e_(ag["rms"]), "reflection" if ag["reflection"] else "rotation",
                         ag["rotation_deg"], ag["flips_pw_recount"]["flipped"], ag["flips_cgal"]["flipped"]))
    fails = sorted({"%s r%d: %s" % (op, i + 1, status(e)[:200]) for i, rd in enumerate(big["rounds"])
                    for op, e in rd.items() if status(e)})
    if fails:
        L += ["", "Failed runs: " + "; ".join(fails)]
    L.append("")
    return L


def markdown(meta, agreement, big):
    L = ["| | |", "|---|---|"]
    for key in ("machine", "date", "commit", "pointweave", "cgal", "threads", "load"):
        v = meta.get(key)
        if isinstance(v, dict):
            v = ", ".join("%s %s" % kv for kv in v.items())
        L.append("| %s | %s |" % (key, v))
    L.append("")
    if agreement:
        L += ["### Agreement with CGAL (chord-length circle border; distances relative to the border radius)", "",
              "| mesh | V | border V | pair | max | RMS | max border | alignment of CGAL onto pointweave | "
              "angle-0 vertex pw / CGAL | flipped pw (report/recount) / CGAL | ≤ 1e-6 |",
              "|---|---:|---:|---|---:|---:|---:|---|---|---|---|"]
        for m in agreement:
            for pair, _, _ in PAIRS:
                r = m["pairs"].get(pair)
                if r is None:
                    continue
                ag = r.get("agreement")
                ep, ec = r["pointweave"], r["cgal"]
                fp = get(ep, "report.flipped_triangles")
                fpr = get(r, "flips_pw_recount.flipped")
                fc = get(r, "flips_cgal.flipped")
                flips = "%s/%s / %s" % ("—" if fp is None else fp, "—" if fpr is None else fpr,
                                        "—" if fc is None else fc)
                if ag:
                    al = "%s %.3f°" % ("reflection" if ag["reflection"] else "rotation", ag["rotation_deg"])
                    L.append("| %s | %d | %s | %s | %s | %s | %s | %s | %d / %d | %s | %s |" % (
                        m["mesh"], m["vertices"], m["border_vertices"] or "—", pair, e_(ag["max"]), e_(ag["rms"]),
                        e_(ag["max_border"]), al, ag["start_vertex_pw"], ag["start_vertex_cgal"], flips,
                        "yes" if ag["meets_1e-6"] else "**no**"))
                else:
                    why = []
                    if status(ep):
                        why.append("pointweave: " + status(ep).split("\n")[-1][:160])
                    if status(ec):
                        why.append("CGAL: " + status(ec).split("\n")[-1][:160])
                    L.append("| %s | %d | %s | %s | — | — | — | %s | — | %s | — |" % (
                        m["mesh"], m["vertices"], m["border_vertices"] or "—", pair,
                        "; ".join(why).replace("|", "/") or "not compared", flips))
        L.append("")
        notes = [(m["mesh"], n) for m in agreement for n in m.get("notes", [])]
        if notes:
            L += ["Notes: " + "; ".join("%s: %s" % x for x in notes), ""]
    for cfg in big or []:
        L += big_markdown(cfg)
    return "\n".join(L) + "\n"


# --------------------------------------------------------------------------- machine


# --------------------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default="/work/data")
    ap.add_argument("--meshes", default=",".join(DISC_MESHES))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="compare_param.json")
    ap.add_argument("--markdown")
    ap.add_argument("--work", help="scratch folder (default: a temporary folder, removed afterwards; "
                                   "with --work the large OFF is kept and reused)")
    ap.add_argument("--keep", action="store_true", help="keep the OBJ outputs in --work")
    ap.add_argument("--pointweave", default=os.path.join(REPO, "target/release/pointweave"))
    ap.add_argument("--cgal-param", default=os.path.join(os.environ.get("PEERS_BUILD", "/work/peers-build"),
                                                         "cgal/cgal_param"))
    ap.add_argument("--source", default=REPO, help="git checkout the pointweave binary was built from")
    ap.add_argument("--big-base", default="poly2x^2+y^2-0.062500")
    ap.add_argument("--big", action="append", metavar="LEVELS:METHODS[:RUNS]",
                    help="a large-disc timing: subdivision levels, comma-separated methods (tutte, mean-value), "
                         "rounds (default 1); repeatable, e.g. --big 5:tutte --big 4:tutte,mean-value:2 "
                         "(default: --big 5:tutte --big 4:tutte,mean-value, about 25 min on the 2-core machine)")
    ap.add_argument("--no-big", action="store_true")
    ap.add_argument("--no-agreement", action="store_true")
    ap.add_argument("--no-reorient", action="store_true",
                    help="do not also compare a consistently re-oriented copy of inconsistently oriented meshes")
    ap.add_argument("--timeout", type=int, default=1800, help="seconds per process")
    ap.add_argument("--wait-idle", type=float, default=0, metavar="SECONDS",
                    help="before each timed run, wait up to SECONDS for the machine to be idle")
    a = ap.parse_args()
    for tool in ("/usr/bin/time", a.pointweave, a.cgal_param):
        if not os.path.exists(tool):
            raise SystemExit("missing %s" % tool)
    work = a.work or tempfile.mkdtemp(prefix="compare_param.")
    os.makedirs(work, exist_ok=True)
    meta = {
        "machine": machine_info(),
        "date": datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "commit": commit_info(a.source),
        "pointweave": os.path.abspath(a.pointweave),
        "cgal": "%s (CGAL %s, Eigen %s; g++ -O2)" % (
            a.cgal_param, sh("dpkg-query -W -f='${Version}' libcgal-dev"),
            sh("dpkg-query -W -f='${Version}' libeigen3-dev")),
        "threads": "pointweave -j %d; CGAL/Eigen single-threaded; OMP_NUM_THREADS=RAYON_NUM_THREADS=%d" % (
            a.threads, a.threads),
        "load": "load average before: %s" % " ".join("%.1f" % x for x in os.getloadavg()),
        "command": " ".join(sys.argv),
    }
    t0 = time.time()
    agreement = []
    if not a.no_agreement:
        for name in [m for m in a.meshes.split(",") if m]:
            path = os.path.join(a.data, "cgal/data/meshes", name + ".off")
            agreement.append(agreement_mesh(a, name, path, work))
            if not agreement[-1]["consistently_oriented"] and not a.no_reorient:
                V, F = read_off(path)
                G = orient_faces(F, len(V))
                if G is None:
                    agreement[-1]["notes"].append("could not be re-oriented (non-orientable or non-manifold)")
                    continue
                rp = os.path.join(work, re.sub(r"[^A-Za-z0-9_.-]", "_", name) + "-reoriented.off")
                write_off(rp, V, G)
                agreement.append(agreement_mesh(a, name + " (re-oriented copy)", rp, work))
                agreement[-1]["notes"].append("%d of %d faces reversed by BFS orientation from face 0, written "
                                              "to %s" % (int((G != F).any(1).sum()), len(F), rp))
    meta["agreement_s"] = time.time() - t0
    big = []
    for spec in ([] if a.no_big else (a.big or ["5:tutte", "4:tutte,mean-value"])):
        parts = spec.split(":")
        levels, methods = int(parts[0]), [m for m in parts[1].split(",") if m]
        runs = int(parts[2]) if len(parts) > 2 else 1
        bad = [m for m in methods if m not in BIG_OPS]
        if bad:
            raise SystemExit("unknown method(s) in --big %s: %s" % (spec, ",".join(bad)))
        t1 = time.time()
        cfg = make_big(a, work, levels)
        print("large disc: %d vertices, %d triangles (%s)" % (cfg["vertices"], cfg["triangles"], cfg["file"]),
              file=sys.stderr, flush=True)
        cfg.update(methods=methods, runs=runs)
        cfg["rounds"], cfg["agreement"] = big_rounds(a, work, cfg, methods, runs)
        cfg["summary"] = big_summary(cfg["rounds"], methods)
        cfg["seconds"] = time.time() - t1
        big.append(cfg)
        md = markdown(meta, agreement, big)  # partial results survive an interrupted run
        with open(a.out, "w") as fh:
            json.dump({"meta": meta, "agreement": agreement, "big": big}, fh, indent=1)
    meta["load"] += ", after: %s" % " ".join("%.1f" % x for x in os.getloadavg())
    meta["total_s"] = time.time() - t0
    write_results(a.out, {"meta": meta, "agreement": agreement, "big": big}, markdown(meta, agreement, big), a.markdown)
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
