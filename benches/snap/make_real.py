#!/usr/bin/env python3
"""make_real.py DATA OUT : for every mesh in the "Closed surfaces" table of
/work/shared/data/DATASETS.md write OUT/<name>.ply (ASCII PLY, x y z only, the mesh's referenced
vertices in file order) and OUT/catalogue.txt (topology by meshkit.topology, the same code as
catalogue.py / metrics.py)."""
import os
import re
import sys

import numpy as np

sys.path.insert(0, "/work/shared/peers")
import meshkit as mk  # noqa: E402

DATA, OUT = sys.argv[1], sys.argv[2]
os.makedirs(OUT, exist_ok=True)
md = open("/work/shared/data/DATASETS.md").read()
sec = md.split("## Closed surfaces", 1)[1].split("\n## ", 1)[0]
rows = []
for line in sec.splitlines():
    m = re.match(r"\|\s*([^|]+?)\s*\|\s*(\d+)\s*\|\s*(\d+)\s*\|\s*(\d+)\s*\|\s*(\S+)\s*\|", line)
    if m:
        rows.append((m.group(1), int(m.group(2)), int(m.group(4)), m.group(5)))


def write_xyz_ply(path, V):
    with open(path, "w") as fh:
        fh.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                 "property float z\nend_header\n" % len(V))
        np.savetxt(fh, V, fmt="%.9g")


hdr = ("%-22s %7s %7s %7s %3s %6s %8s %5s %6s %5s %8s %5s %6s  %s" %
       ("name", "V", "V_file", "F", "cc", "closed", "manifold", "loops", "chi", "genus", "oriented",
        "dupV", "md_gen", "source"))
L = ["# Closed development-set meshes (DATASETS.md 'Closed surfaces'); point clouds = referenced vertices,",
     "# written to <name>.ply (ASCII, x y z only). Topology: meshkit.topology (as catalogue.py/metrics.py).",
     "# V = referenced vertices = points in <name>.ply; manifold = no non-manifold edges or vertices;",
     "# oriented = no inconsistently oriented edges; dupV = vertices sharing a position with another;",
     "# md_gen = genus stated in DATASETS.md.", hdr]
for name, vmd, gmd, rel in rows:
    p = os.path.join(DATA, rel)
    g = mk.load(p)
    t = mk.topology(g.V, g.F)
    used = np.unique(g.F)
    V = g.V[used] if len(used) != len(g.V) else g.V
    write_xyz_ply(os.path.join(OUT, name + ".ply"), V)
    _, cnt = np.unique(V, axis=0, return_counts=True)
    dup = int(cnt[cnt > 1].sum())
    manifold = t["edge_manifold"] and t["vertex_manifold"]
    L.append("%-22s %7d %7d %7d %3d %6s %8s %5d %6d %5s %8s %5d %6d  %s" % (
        name, t["V"], t["V_file"], t["F"], t["components"], "yes" if t["closed"] else "no",
        "yes" if manifold else "no(%d/%d)" % (t["nonmanifold_edges"], t["nonmanifold_vertices"]),
        t["boundary_loops"], t["euler_characteristic"], t["genus"],
        "yes" if t["inconsistent_orientation_edges"] == 0 else "no", dup, gmd, rel))
    if t["V"] != vmd or t["genus"] != gmd or not t["closed"]:
        L.append("#   ^ differs from DATASETS.md (V %d, genus %d)" % (vmd, gmd))
open(os.path.join(OUT, "catalogue.txt"), "w").write("\n".join(L) + "\n")
print("\n".join(L))
