#!/usr/bin/env python3
"""Agreement of pointweave's mesh topology report with the reference metrics (peers/metrics.py).

For every mesh listed in DATASETS.md (paths relative to the data directory) this runs

    python3 PEERS/metrics.py mesh FILE --json OUT --no-selfint      (the reference)
    CMD with {mesh} replaced by FILE                                 (ours: prints the JSON report)

and compares, per mesh:

    boundary_loops, euler_characteristic, genus, edge_manifold, vertex_manifold, closed  (required)
    faces, edges, referenced vertices, components, consistently oriented, duplicate faces,
    degenerate faces (= metrics' zero_area_faces), unreferenced vertices, non-manifold
    edge/vertex counts                                                                   (also checked)

Conventions: our `genus` is null for a non-edge- or non-vertex-manifold mesh, where metrics.py
still prints its formula (meaningless there): null against a non-manifold reference counts as
agreement ("n/a"). metrics.py first welds vertices with equal float32 positions; our check by default
welds bit-identical positions (`--weld exact`, which never merges distinct vertices; `--weld f32`
mirrors metrics.py exactly) and gives the same numbers on every development mesh; the number welded is compared too
(`welded_duplicate_vertices`; CGAL's oblong-shuffled and diplodocus have 2 each).

Prints a table; exits 1 on any disagreement (or failed run), 0 otherwise.

    scripts/compare_check.py --data DATA [--cmd "target/release/pointweave check --json {mesh}"]
                             [--datasets ../shared/data/DATASETS.md | --glob 'cgal/data/meshes/*.off']
                             [--peers ../shared/peers] [-j 2] [--only REGEX] [--json OUT]
"""
import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SHARED = os.path.normpath(os.path.join(ROOT, "..", "shared"))
DEFAULT_CMD = os.path.join(ROOT, "target", "release", "examples", "check_mesh") + " {mesh}"

REQUIRED = ["boundary_loops", "euler_characteristic", "genus", "edge_manifold", "vertex_manifold", "closed"]


def mesh_paths(datasets_md):
    """File column of every table row of DATASETS.md that names a mesh file, in order, unique."""
    out = []
    for line in open(datasets_md, encoding="utf-8"):
        if not line.startswith("|"):
            continue
        for cell in (c.strip().strip("`") for c in line.strip().strip("|").split("|")):
            if re.fullmatch(r"[\w./^+\-]+\.(off|ply|obj|stl)", cell) and cell not in out:
                out.append(cell)
    return out


def run_reference(peers, path, timeout):
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as fh:
        out = fh.name
    try:
        cmd = [sys.executable, os.path.join(peers, "metrics.py"), "mesh", path, "--json", out, "--no-selfint"]
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        if p.returncode != 0:
            raise RuntimeError("metrics.py failed: " + (p.stderr.strip().splitlines() or ["?"])[-1])
        with open(out) as fh:
            return json.load(fh)
    finally:
        os.unlink(out)


def run_ours(template, path, timeout):
    cmd = [a.replace("{mesh}", path) for a in shlex.split(template)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError("our check failed (exit %d): %s" % (p.returncode, p.stderr.strip()[-300:]))
    return json.loads(p.stdout)


def compare(ours, ref):
    """(list of (field, ours, ref, agree)) for the required and the extra fields."""
    ref_manifold = ref.get("nonmanifold_edges", 0) == 0 and ref.get("nonmanifold_vertices", 0) == 0
    rows = []

    def add(name, a, b, required=False):
        rows.append((name, a, b, a == b, required))

    for k in ["boundary_loops", "euler_characteristic", "edge_manifold", "vertex_manifold", "closed"]:
        add(k, ours.get(k), ref.get(k), True)
    g, rg = ours.get("genus"), ref.get("genus")
    if g is None and not ref_manifold:
        rows.append(("genus", None, rg, True, True))  # n/a: not manifold
    else:
        add("genus", g, rg, True)
    extras = [
        ("faces", "faces", "F"),
        ("edges", "edges", "E"),
        ("referenced_vertices", "referenced_vertices", "V"),
        ("components", "components", "components"),
        ("duplicate_faces", "duplicate_faces", "duplicate_faces"),
        ("degenerate_faces", "degenerate_faces", "zero_area_faces"),
        ("unreferenced_vertices", "unreferenced_vertices", "unreferenced_vertices"),
        ("non_manifold_edges", "non_manifold_edges", "nonmanifold_edges"),
        ("non_manifold_vertices", "non_manifold_vertices", "nonmanifold_vertices"),
    ]
    for name, ok, rk in extras:
        add(name, ours.get(ok), ref.get(rk))
    add("consistently_oriented", ours.get("consistently_oriented"), ref.get("inconsistent_orientation_edges") == 0)
    add("welded_duplicate_vertices", ours.get("welded_duplicate_vertices", 0), ref.get("welded_duplicate_vertices", 0))
    return rows


def fmt(v):
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "y" if v else "n"
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return str(v)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=os.environ.get("POINTWEAVE_DATA", "/work/data"), help="data directory")
    ap.add_argument("--cmd", default=DEFAULT_CMD, help="our command; {mesh} is replaced by the file (default: %(default)s)")
    ap.add_argument("--datasets", default=os.path.join(SHARED, "data", "DATASETS.md"))
    ap.add_argument("--peers", default=os.path.join(SHARED, "peers"))
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=900)
    ap.add_argument("--only", help="regular expression on the mesh path")
    ap.add_argument("--glob", help="instead of DATASETS.md, every file matching this glob below --data "
                    "(e.g. 'cgal/data/meshes/*.off')")
    ap.add_argument("--json", help="write the per-mesh comparison here")
    x = ap.parse_args()

    if x.glob:
        import glob
        paths = sorted(os.path.relpath(p, x.data) for p in glob.glob(os.path.join(x.data, x.glob)))
    else:
        paths = mesh_paths(x.datasets)
    if x.only:
        paths = [p for p in paths if re.search(x.only, p)]
    if not paths:
        print("no meshes found in", x.datasets, file=sys.stderr)
        return 1

    def one(rel):
        path = os.path.join(x.data, rel)
        try:
            if not os.path.exists(path):
                raise RuntimeError("missing file")
            ref = run_reference(x.peers, path, x.timeout)
            if ref.get("error") == "no faces":
                return rel, None, ref, None, None  # a point set: nothing to compare
            ours = run_ours(x.cmd, path, x.timeout)
            return rel, ours, ref, compare(ours, ref), None
        except Exception as e:  # noqa: BLE001 - reported as a failure row
            return rel, None, None, None, str(e)

    with ThreadPoolExecutor(max_workers=max(1, x.jobs)) as pool:
        results = list(pool.map(one, paths))

    head = ["mesh", "F", "loops", "chi", "genus", "e-man", "v-man", "closed", "also", "status"]
    table = []
    bad = skipped = 0
    dump = []
    for rel, ours, ref, rows, err in results:
        name = os.path.splitext(os.path.basename(rel))[0]
        if rows is None and not err:
            skipped += 1
            table.append([name, "0", "", "", "", "", "", "", "", "skipped: no faces (point set)"])
            dump.append({"mesh": rel, "skipped": "no faces"})
            continue
        if err:
            bad += 1
            table.append([name, "", "", "", "", "", "", "", "", "ERROR: " + err])
            dump.append({"mesh": rel, "error": err})
            continue
        by = {r[0]: r for r in rows}

        def cell(k):
            _, a, b, agree, _ = by[k]
            if k == "genus" and a is None and agree:
                return "n/a (%s)" % fmt(b)
            return fmt(a) if agree else "%s!=%s" % (fmt(a), fmt(b))

        extra_bad = [r for r in rows if not r[4] and not r[3]]
        req_bad = [r for r in rows if r[4] and not r[3]]
        also = "ok" if not extra_bad else ", ".join("%s %s!=%s" % (r[0], fmt(r[1]), fmt(r[2])) for r in extra_bad)
        status = "ok" if not (req_bad or extra_bad) else "DIFF"
        bad += status != "ok"
        table.append([name, str(ours.get("faces")), cell("boundary_loops"), cell("euler_characteristic"), cell("genus"),
                      cell("edge_manifold"), cell("vertex_manifold"), cell("closed"), also, status])
        dump.append({"mesh": rel, "agree": status == "ok",
                     "fields": {r[0]: {"ours": r[1], "ref": r[2], "agree": r[3]} for r in rows}})

    widths = [max(len(h), *(len(r[i]) for r in table)) for i, h in enumerate(head)]
    line = lambda r: "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |"  # noqa: E731
    print(line(head))
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for r in table:
        print(line(r))
    print("\n%d meshes, %d agree, %d disagree or failed, %d skipped (required: %s; 'also': faces, edges, V, "
          "components, orientation, duplicate/degenerate/unreferenced, non-manifold counts, welded vertices)"
          % (len(table), len(table) - bad - skipped, bad, skipped, ", ".join(REQUIRED)))
    if x.json:
        with open(x.json, "w") as fh:
            json.dump(dump, fh, indent=1)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
