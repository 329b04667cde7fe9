#!/usr/bin/env python3
"""Score `pointweave mesh` on clouds made of the vertices of real meshes with boundaries.

    eval_mesh_real.py [--data DATA] [--pointweave BIN] [--work DIR] [--normals given|estimated|both]
                      [--models a,b,...] [--method auto|meshless|holes] [--threads 2] [--timeout 300]
                      [--json results.json] [--peers] [--peers-dir DIR] [--cgal-bin DIR]

DATA (default /work/data) is the folder of ../shared/data/get-data.sh. The models are DISC (one
boundary loop) and MULTI (several loops) of eval_boundary_real.py, whose readers and cloud
construction are reused: the cloud is the mesh's referenced vertices, written as binary PLY
x y z (estimated normals) or x y z nx ny nz (given: area-weighted vertex normals of the mesh,
normalised). For each cloud:

* `pointweave mesh CLOUD.ply -o OUT.ply --method METHOD --json -q -j THREADS` (timeout per run;
  METHOD default auto = the holes pipeline, reported as "meshless" when it finds no hole; meshless
  fills every hole, holes keeps them open with virtual points), keeping the exit status, the first
  stderr line on failure and the JSON report (method, topology, points used / dropped, holes
  ignored (meshless) or the holes list and holes_not_laid_out (holes), virtual points, edge_flips,
  flipped_against_normals, solver, stages, timings);
* the output is scored against the original mesh with the shared metrics
  (`../shared/peers/metrics.py mesh OUT --ref MESH.off --json M.json --no-selfint`): distances are
  fractions of the reference bbox diagonal, shown in % of it;
* needles near holes (MULTI models): among the output triangles with a vertex within 3 s of a
  boundary loop of the reference mesh (any loop, the outer one included; s = mean 1-NN distance
  of the cloud; distance to the loop's edges, sampled every s/4), the share with aspect ratio
  > 10 (longest edge over the height onto it = longest edge^2 / (2 area));
* disc criteria (DISC models): edge- and vertex-manifold, exactly one boundary loop, Euler
  characteristic 1, all points used, flipped_against_normals == 0, Hausdorff <= 1 % of the
  diagonal;
* holes criteria (MULTI models): the same with as many boundary loops as the reference mesh (L)
  and Euler characteristic 1 - (L - 1).
The failed criteria are listed in the disc / multi column (PASS or FAIL (criteria)).

With --peers the given-normals clouds also go to Open3D ball pivoting (radii 1.5s, 3s, 6s), PCL
greedy projection (radius 2 r20, mu 2.5) and CGAL advancing front (points only), with the
parameters and spacing statistics of ../shared/peers/bench.py (s = mean 1-NN distance, r20 = mean
distance to the 20th neighbour). Like bench.py, the peers read float32 PLY copies of the cloud
(pcl_ply2pcd keeps doubles as 8-byte fields, which pcl_gp3_surface then fails to match). Their
outputs are scored with the same metrics.py call; "points used" = referenced output vertices.

Everything is written to --work (default /tmp/eval_mesh; our outputs are MODEL.NORMALS.METHOD.out.ply);
the raw numbers go to --json (default WORK/results.<normals>[.peers].json). Run one heavy process at
a time: the runs are sequential.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from peerbench import run_bounded, spacing_stats  # noqa: E402
from eval_boundary_real import DISC, MULTI, boundary_loops, read_off, vertex_normals, write_ply  # noqa: E402

RADII = (1.5, 3.0, 6.0)  # ball pivoting radii, multiples of s (bench.py o3d_bpa)
GP3_RADIUS, GP3_MU = 2.0, 2.5  # greedy projection radius in r20, mu (bench.py pcl_gp3)




def first_line(text):
    lines = [l.strip() for l in (text or "").splitlines() if l.strip()]
    return lines[0] if lines else ""


def score(out, ref, args, tag):
    """metrics.py mesh OUT --ref REF --json M.json --no-selfint; the dict it writes."""
    mj = out + ".metrics.json"
    if os.path.exists(mj):
        os.remove(mj)
    r = run([sys.executable, os.path.join(args.peers_dir, "metrics.py"), "mesh", out, "--ref", ref,
             "--json", mj, "--no-selfint"], 3600)
    if r["rc"] != 0 or not os.path.exists(mj):
        print("  %s: metrics failed: %s" % (tag, first_line(r["stderr"])), file=sys.stderr)
        return {"error": "metrics failed: " + first_line(r["stderr"])}
    return json.load(open(mj))


def load_cloud(path):
    """Referenced vertices of the mesh, its faces renumbered, unit area-weighted vertex normals."""
    v, faces = read_off(path)
    used = sorted({i for f in faces for i in f})
    remap = {old: new for new, old in enumerate(used)}
    faces = [[remap[i] for i in f] for f in faces]
    v = v[used]
    n = vertex_normals(v, faces)
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    ln[ln == 0] = 1
    return v, faces, n / ln


PLY_TYPES = {"char": "i1", "uchar": "u1", "short": "<i2", "ushort": "<u2", "int": "<i4", "uint": "<u4",
             "float": "<f4", "double": "<f8", "int8": "i1", "uint8": "u1", "int16": "<i2", "uint16": "<u2",
             "int32": "<i4", "uint32": "<u4", "float32": "<f4", "float64": "<f8"}


def read_ply(path):
    """Vertex x, y, z and triangles of a binary little-endian PLY: (V, F), F None when the faces are
    not triangles in a `list <count type> <index type> vertex_indices` element; (None, None) when the
    file is not binary little-endian or has list properties on its vertices."""
    with open(path, "rb") as f:
        head = []
        while True:
            line = f.readline().decode("ascii", "replace").strip()
            head.append(line)
            if line == "end_header" or not line:
                break
        if "format binary_little_endian 1.0" not in head:
            return None, None
        elems, cur = {}, None
        for line in head:
            t = line.split()
            if t[:1] == ["element"]:
                cur = elems.setdefault(t[1], {"n": int(t[2]), "props": []})
            elif t[:1] == ["property"] and cur is not None:
                cur["props"].append(t[1:])
        vert = elems.get("vertex", {"n": 0, "props": []})
        if any(p[0] == "list" for p in vert["props"]):
            return None, None
        props = [(p[1], PLY_TYPES[p[0]]) for p in vert["props"]]
        a = np.frombuffer(f.read(vert["n"] * np.dtype(props).itemsize), dtype=props, count=vert["n"])
        V = np.stack([a["x"], a["y"], a["z"]], 1).astype(float)
        face = elems.get("face")
        F = None
        if face and len(face["props"]) == 1 and face["props"][0][0] == "list":
            _, ct, it, _ = face["props"][0]
            dt = [("c", PLY_TYPES[ct]), ("i", PLY_TYPES[it], 3)]
            raw = f.read(face["n"] * np.dtype(dt).itemsize)
            if len(raw) == face["n"] * np.dtype(dt).itemsize:
                fa = np.frombuffer(raw, dtype=dt, count=face["n"])
                if np.all(fa["c"] == 3):
                    F = fa["i"].astype(np.int64)
    return V, F


def run(cmd, timeout):
    """peerbench.run_bounded as a dict: rc (None on timeout), wall_s, stdout, stderr."""
    rc, out, err, secs = run_bounded(cmd, timeout)
    return {"rc": rc, "wall_s": secs, "stdout": out, "stderr": err}


def needles_near_loops(V, F, loop_pts, loops, s, near=3.0, aspect=10.0):
    """Triangles of (V, F) with a vertex within `near` s of a reference loop (its points loop_pts,
    the loops as index lists; edges sampled every s/4) and the share of them with aspect ratio
    (longest edge / height onto it) > `aspect`."""
    samples = []
    for loop in loops:
        p, q = loop_pts[loop], loop_pts[np.roll(loop, -1)]
        for a, b in zip(p, q):
            k = max(1, int(np.ceil(np.linalg.norm(b - a) / (s / 4))))
            samples.append(a + np.linspace(0, 1, k, endpoint=False)[:, None] * (b - a))
    d, _ = cKDTree(np.concatenate(samples)).query(V)
    tri = F[(d[F] <= near * s).any(1)]
    P0, P1, P2 = V[tri[:, 0]], V[tri[:, 1]], V[tri[:, 2]]
    longest2 = np.max([((P1 - P0) ** 2).sum(1), ((P2 - P1) ** 2).sum(1), ((P0 - P2) ** 2).sum(1)], axis=0)
    area2 = np.linalg.norm(np.cross(P1 - P0, P2 - P0), axis=1)  # twice the area
    bad = int((~(longest2 <= aspect * area2)).sum())  # degenerate (NaN) triangles count as needles
    return {"near_triangles": int(len(tri)), "needles": bad, "share": bad / len(tri) if len(tri) else None,
            "spacing": s}


def ours(model, mode, v, n, ref, loops, args):
    stem = os.path.join(args.work, "%s.%s" % (model.replace("^", "_"), mode))
    cloud, out = stem + ".ply", "%s.%s.out.ply" % (stem, args.method)
    write_ply(cloud, v, n if mode == "given" else None)
    if os.path.exists(out):
        os.remove(out)
    cmd = [args.pointweave, "mesh", cloud, "-o", out, "--method", args.method, "--json", "-q", "-j",
           str(args.threads)]
    r = run(cmd, args.timeout)
    row = {"model": model, "normals": mode, "set": "disc" if model in DISC else "multi", "points": len(v),
           "ref_loops": len(loops), "cmd": " ".join(cmd), "rc": r["rc"], "wall_s": r["wall_s"]}
    if r["rc"] is None:
        row["error"] = "timeout (%d s)" % args.timeout
        return row
    if r["rc"] != 0:
        row["error"] = "rc=%d: %s" % (r["rc"], first_line(r["stderr"]))
        return row
    try:
        rep = json.loads(r["stdout"])
    except ValueError:
        row["error"] = "no JSON report on stdout: " + first_line(r["stdout"] or r["stderr"])
        return row
    row["report"] = rep
    row["total_s"] = sum(x for x in rep.get("timings", {}).values() if isinstance(x, (int, float)))
    ov, of = read_ply(out)
    row["vertices_are_input"] = bool(ov is not None and ov.shape == v.shape and np.array_equal(ov, v))
    if row["set"] == "multi" and of is not None:
        row["needles"] = needles_near_loops(ov, of, v, loops, spacing_stats(v)["s"])
    row["m"] = score(out, ref, args, "%s/%s" % (model, mode))
    return row


def failed_criteria(row):
    """Failed disc (DISC models) or holes (MULTI models) criteria (empty list = PASS): as many
    boundary loops as the reference (one for a disc), χ = 1 - holes, the rest alike."""
    if "error" in row:
        return ["run"]
    t, rep, m = row["report"]["topology"], row["report"], row["m"]
    loops = 1 if row["set"] == "disc" else row["ref_loops"]
    failed = []
    if not (t.get("edge_manifold") and t.get("vertex_manifold")):
        failed.append("manifold")
    if t.get("boundary_loops") != loops:
        failed.append("loops")
    if t.get("euler_characteristic") != 1 - (loops - 1):
        failed.append("chi")
    if rep.get("points_used") != row["points"] or rep.get("points_dropped"):
        failed.append("points")
    if rep.get("flipped_against_normals") != 0:
        failed.append("flipped")
    if m.get("hausdorff") is None or m["hausdorff"] > 0.01:
        failed.append("H")
    return failed


# ----------------------------------------------------------------------------- peers


def write_ply_f32(path, pts, normals=None):
    cols = pts if normals is None else np.hstack([pts, normals])
    props = ["x", "y", "z"] + ([] if normals is None else ["nx", "ny", "nz"])
    header = "ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(pts)
    header += "".join("property float %s\n" % p for p in props) + "end_header\n"
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(np.ascontiguousarray(cols, dtype="<f4").tobytes())


def core_seconds(peer, log, out):
    """The tool's own timing: JSON line on stderr (Open3D core_s, CGAL total_s), PCL's OUT.time."""
    if peer == "pcl_gp3":
        try:
            for line in open(out + ".time"):
                if "Elapsed (wall clock)" in line:
                    sec = 0.0
                    for p in line.split("):")[-1].strip().split(":"):
                        sec = sec * 60 + float(p)
                    return sec
        except FileNotFoundError:
            return None
        return None
    for line in log.splitlines():
        line = line.strip()
        if line.startswith("{") and ("core_s" in line or "total_s" in line):
            try:
                j = json.loads(line)
                return j.get("core_s", j.get("total_s"))
            except ValueError:
                pass
    return None


def referenced_vertices(path, peers_dir):
    sys.path.insert(0, peers_dir)
    import meshkit as mk
    g = mk.load(path)
    return 0 if g.F is None or len(g.F) == 0 else int(len(np.unique(g.F)))


def peers(model, v, n, ref, args):
    stem = os.path.join(args.work, model.replace("^", "_"))
    inp, pts = stem + ".f32.ply", stem + ".f32.pts.ply"
    write_ply_f32(inp, v, n)
    write_ply_f32(pts, v)
    st = spacing_stats(v)
    radii = ",".join("%.6g" % (k * st["s"]) for k in RADII)
    table = [
        ("o3d_bpa", "ply", [sys.executable, os.path.join(args.peers_dir, "run_open3d.py"), "bpa", inp, "{out}",
                            "--radii", radii]),
        ("pcl_gp3", "ply", [os.path.join(args.peers_dir, "run_pcl.sh"), "gp3", inp, "{out}",
                            "radius", "%.6g" % (GP3_RADIUS * st["r20"]), "mu", "%g" % GP3_MU]),
        ("cgal_afront", "off", [os.path.join(args.cgal_bin, "cgal_afront"), pts, "{out}"]),
    ]
    rows = []
    for peer, ext, tmpl in table:
        out = "%s.%s.%s" % (stem, peer, ext)
        for f in (out, out + ".time"):
            if os.path.exists(f):
                os.remove(f)
        cmd = [out if a == "{out}" else a for a in tmpl]
        r = run(cmd, args.timeout)
        row = {"model": model, "peer": peer, "set": "disc" if model in DISC else "multi", "points": len(v),
               "cmd": " ".join(cmd), "rc": r["rc"], "wall_s": r["wall_s"], "spacing": st}
        log = (r["stdout"] or "") + (r["stderr"] or "")
        with open(out + ".log", "w") as f:
            f.write(log)
        row["core_s"] = core_seconds(peer, log, out)
        if r["rc"] is None:
            row["error"] = "timeout (%d s)" % args.timeout
        elif r["rc"] != 0 or not os.path.exists(out):
            row["error"] = "rc=%d: %s" % (r["rc"], first_line(r["stderr"]))
        else:
            row["points_used"] = referenced_vertices(out, args.peers_dir)
            row["m"] = score(out, ref, args, "%s/%s" % (model, peer))
        rows.append(row)
        print("  %s %s: %s %.1f s" % (model, peer, row.get("error", "ok"), r["wall_s"]), file=sys.stderr, flush=True)
    return rows


# ----------------------------------------------------------------------------- tables
def pct(x, nd):
    return "–" if x is None else ("%." + str(nd) + "f") % (100 * x)


def flip_ref(m):
    """flipped_vs_ref_frac in %, * when the largest component is globally inverted (a convention)."""
    return pct(m.get("flipped_vs_ref_frac"), 2) + ("*" if m.get("largest_component_inverted") else "")


def yn(a, b):
    return "%s/%s" % ("y" if a else "n", "y" if b else "n")


OURS_COLS = ["model", "normals", "method", "points", "ref loops", "loops", "χ", "manifold e/v", "used / dropped",
             "holes open / filled", "edge flips", "flip ours", "flip ref %", "H %", "out→ref %", "ref→out %",
             "needles near holes %", "time s", "disc", "multi"]
PEER_COLS = ["model", "peer", "points", "ref loops", "loops", "χ", "manifold e/v", "used", "flip ref %", "H %",
             "out→ref %", "ref→out %", "time s", "core s"]


def md_row(cells, ncols, tail=1):
    """A table row; short rows are padded before their last `tail` cells."""
    cells = [str(c) for c in cells]
    return "| " + " | ".join(cells[:-tail] + [""] * (ncols - len(cells)) + cells[-tail:]) + " |"


TEXT_COLS = {"model", "normals", "method", "peer", "manifold e/v", "disc", "multi"}  # left-aligned; the rest: numbers


def md_head(cols):
    return "| %s |\n|%s|" % (" | ".join(cols), "|".join("---" if c in TEXT_COLS else "---:" for c in cols))


def metric_cells(m):
    return [m.get("boundary_loops"), m.get("euler_characteristic")]


def holes_cell(rep):
    """Holes kept open / filled: the holes method's laid-out / not laid-out holes, meshless fills all."""
    if "holes" in rep:
        filled = rep.get("holes_not_laid_out", 0)
        return "%d / %d" % (len(rep["holes"]) - filled, filled)
    return "0 / %s" % rep.get("holes_ignored")


def verdict_cells(r, verdict):
    """The disc and multi cells: the verdict in the row's set, – in the other."""
    return [verdict, "–"] if r["set"] == "disc" else ["–", verdict]


def ours_line(r):
    head = [r["model"], r["normals"], r.get("report", {}).get("method", "–"), r["points"], r["ref_loops"]]
    if "error" in r:
        return md_row(head + ["error: " + r["error"][:100]] + verdict_cells(r, "FAIL (run)"), len(OURS_COLS), 2)
    rep, t, m = r["report"], r["report"]["topology"], r["m"]
    failed = failed_criteria(r)
    verdict = "PASS" if not failed else "FAIL (%s)" % ", ".join(failed)
    notes = [] if r["vertices_are_input"] else ["vertices != input"]
    if "error" in m:
        notes.append(m["error"][:60])
    elif metric_cells(m) != [t.get("boundary_loops"), t.get("euler_characteristic")]:
        notes.append("metrics: %s loops, χ %s" % tuple(metric_cells(m)))
    if notes:
        verdict += " [%s]" % "; ".join(notes)
    return md_row(head + [
        t.get("boundary_loops"), t.get("euler_characteristic"), yn(t.get("edge_manifold"), t.get("vertex_manifold")),
        "%s / %s" % (rep.get("points_used"), rep.get("points_dropped")), holes_cell(rep), rep.get("edge_flips"),
        rep.get("flipped_against_normals"), flip_ref(m), pct(m.get("hausdorff"), 3),
        pct(m.get("d_out_ref_mean"), 4), pct(m.get("d_ref_out_mean"), 4),
        pct(r["needles"]["share"], 2) if "needles" in r else "–", "%.3f" % r["total_s"]] + verdict_cells(r, verdict),
        len(OURS_COLS), 2)


def peer_line(r):
    head = [r["model"], r["peer"], r["points"], r["ref_loops"]]
    tail = ["%.2f" % r["wall_s"], "–" if r["core_s"] is None else "%.2f" % r["core_s"]]
    m = r.get("m", {})
    if "error" in r or "error" in m or "F" not in m:
        return md_row(head + ["error: " + r.get("error", m.get("error", "no faces"))[:100]] + [""] * 7 + tail,
                      len(PEER_COLS))
    return md_row(head + metric_cells(m) + [
        yn(m.get("edge_manifold"), m.get("vertex_manifold")), r["points_used"], flip_ref(m),
        pct(m.get("hausdorff"), 3), pct(m.get("d_out_ref_mean"), 4), pct(m.get("d_ref_out_mean"), 4)] + tail,
        len(PEER_COLS))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="/work/data")
    ap.add_argument("--pointweave", default="/work/pw-bin/pointweave")
    ap.add_argument("--work", default="/tmp/eval_mesh")
    ap.add_argument("--normals", choices=["given", "estimated", "both"], default="both")
    ap.add_argument("--models", default=None, help="comma-separated subset (default: DISC + MULTI)")
    ap.add_argument("--method", choices=["auto", "meshless", "holes"], default="auto",
                    help="passed to pointweave mesh (default auto)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--timeout", type=int, default=300, help="seconds per run (ours and each peer)")
    ap.add_argument("--json", default=None)
    ap.add_argument("--peers", action="store_true", help="also run the peers on the given-normals clouds")
    ap.add_argument("--peers-dir", default="/work/shared/peers")
    ap.add_argument("--cgal-bin", default="/work/peers-build/cgal")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    models = args.models.split(",") if args.models else DISC + MULTI
    modes = ["given", "estimated"] if args.normals == "both" else [args.normals]
    json_path = args.json or os.path.join(args.work, "results.%s%s.json" % (args.normals, ".peers" if args.peers else ""))
    t_start = time.time()
    rows, prow = [], []
    for model in models:
        ref = os.path.join(args.data, "cgal/data/meshes/%s.off" % model)
        v, faces, n = load_cloud(ref)
        loops = boundary_loops(faces)
        for mode in modes:
            r = ours(model, mode, v, n, ref, loops, args)
            rows.append(r)
            print("  %s %s: %s %.1f s" % (model, mode, r.get("error", "ok"), r["wall_s"]), file=sys.stderr, flush=True)
        if args.peers:
            for r in peers(model, v, n, ref, args):
                r["ref_loops"] = len(loops)
                prow.append(r)

    print("## pointweave mesh --method %s\n" % args.method)
    print("method = the report's; distances in % of the reference bbox diagonal; H = two-sided Hausdorff, "
          "out→ref / ref→out = mean distances; holes open / filled = holes kept open (holes: laid out) / filled "
          "(meshless: holes_ignored; holes: not laid out); edge flips = diagonals flipped to the normals; flip ours "
          "= flipped_against_normals (faces), flip ref = flipped_vs_ref_frac (%, * = largest component inverted); "
          "e/v manifold; needles near holes = triangles with aspect > 10 among those with a vertex within 3 "
          "spacings of a reference boundary loop (%, MULTI); time = sum of the report's timings (s). Disc "
          "criteria (DISC): manifold, 1 loop, χ = 1, all points used, flip ours = 0, H ≤ 1 %. Holes criteria "
          "(MULTI, column multi): the same with loops = ref loops and χ = 1 − (ref loops − 1).\n")
    print(md_head(OURS_COLS))
    for r in rows:
        print(ours_line(r))
    print()
    for kind, crit in (("disc", "disc"), ("multi", "holes")):
        runs = [r for r in rows if r["set"] == kind]
        if runs:
            npass = sum(not failed_criteria(r) for r in runs)
            print("%d of %d %s runs pass the %s criteria" % (npass, len(runs), kind.upper(), crit))
    if args.peers:
        print("\n## peers (given-normals clouds)\n")
        print("Same metrics; used = referenced output vertices; time = wall clock of the whole process (s), "
              "core = the tool's own timing.\n")
        print(md_head(PEER_COLS))
        for r in prow:
            print(peer_line(r))
    wall = time.time() - t_start
    print("\nwall time %.1f s" % wall)
    with open(json_path, "w") as f:
        json.dump({"args": vars(args), "wall_s": wall, "ours": rows, "peers": prow}, f, indent=1,
                  default=lambda o: o.item() if hasattr(o, "item") else str(o))
    print("raw numbers: %s" % json_path)


if __name__ == "__main__":
    main()
