#!/usr/bin/env python3
"""run_peers.py [--cases a,b] [--tools x,y] [--force] : every tool on every case in in/*.meta.json.
Each job: /usr/bin/time -f "%e %M" -o OUT.time timeout 300 bash -c CMD (the whole runner runs
under nice -n 10, children inherit it), then metrics.py mesh OUT --ref REF --json OUT.m.json.
Appends one JSON record per job to results.jsonl (a job already there is skipped unless --force;
later records win). Commands/parameters = bench.py PEERS["recon"] (o3d_poisson also at depth 10)."""
import argparse, glob, json, os, subprocess, sys, time

W = os.path.dirname(os.path.abspath(__file__))
P = "/work/shared/peers"
B = "/work/peers-build/cgal"
TIMEOUT = 300
O3D = "python3 %s/run_open3d.py" % P
PML = "python3 %s/run_pymeshlab.py" % P
TOOLS = [  # id, ext, command template (bench.py PEERS["recon"])
    ("o3d_poisson_d9", "ply", O3D + " poisson {inp} {out} --depth 9"),
    ("o3d_poisson_d10", "ply", O3D + " poisson {inp} {out} --depth 10"),
    ("o3d_bpa", "ply", O3D + " bpa {inp} {out} --radii {s15},{s3},{s6}"),
    ("cgal_afront", "off", B + "/cgal_afront {pts} {out}"),
    ("cgal_poisson", "off", B + "/cgal_poisson {inp} {out}"),
    ("pml_spoisson", "ply", PML + " spoisson {inp} {out} --depth 9 --threads 1"),
    ("pointweave", "ply", W + "/pointweave mesh {src} -o {out} --method snap --json > {out_noext}.json"),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default=""); ap.add_argument("--tools", default="")
    ap.add_argument("--force", action="store_true")
    a = ap.parse_args()
    if os.nice(0) < 10:
        os.nice(10 - os.nice(0))
    res = os.path.join(W, "results.jsonl")
    done = set()
    if os.path.exists(res):
        for l in open(res):
            if l.strip():
                r = json.loads(l); done.add((r["case"], r["tool"]))
    metas = [json.load(open(f)) for f in sorted(glob.glob(W + "/in/*.meta.json"))]
    order = [l.split()[0] for l in open(W + "/cases.txt") if l.strip() and not l.startswith("#")]
    metas.sort(key=lambda m: order.index(m["case"]))
    od = os.path.join(W, "out"); os.makedirs(od, exist_ok=True)
    for m in metas:
        if a.cases and m["case"] not in a.cases.split(","):
            continue
        for tool, ext, tmpl in TOOLS:
            if a.tools and tool not in a.tools.split(","):
                continue
            if (m["case"], tool) in done and not a.force:
                continue
            stem = os.path.join(od, "%s.%s" % (m["case"], tool))
            out = stem + "." + ext
            for f in glob.glob(stem + ".*"):
                os.remove(f)
            s = m["s"]
            cmd = tmpl.format(inp=m["inp"], pts=m["pts"], src=m["src"], out=out, out_noext=stem,
                              s15="%.6g" % (1.5 * s), s3="%.6g" % (3 * s), s6="%.6g" % (6 * s))
            rec = {"case": m["case"], "kind": m["kind"], "tool": tool, "n": m["n"], "s": s,
                   "expected_genus": m["expected_genus"], "ref": m["ref"], "out": out, "cmd": cmd}
            t0 = time.time()
            with open(stem + ".log", "w") as lg:
                p = subprocess.run(["/usr/bin/time", "-f", "%e %M", "-o", stem + ".time", "timeout", str(TIMEOUT),
                                    "bash", "-c", cmd], stdout=lg, stderr=subprocess.STDOUT)
            rec["rc"] = p.returncode
            try:
                last = open(stem + ".time").read().strip().splitlines()[-1].split()
                rec["wall_s"], rec["peak_mb"] = float(last[0]), int(last[1]) / 1024.0
            except Exception:
                pass
            if p.returncode == 124:
                rec["status"] = "timeout (%ds)" % TIMEOUT
            elif p.returncode != 0 or not os.path.exists(out):
                tail = open(stem + ".log", errors="replace").read().strip().splitlines()[-3:]
                rec["status"] = "failed rc=%d: %s" % (p.returncode, " | ".join(tail)[-300:])
            else:
                rec["status"] = "ok"
            for l in open(stem + ".log", errors="replace"):  # tool-reported core time (json line)
                l = l.strip()
                if l.startswith("{") and ("core_s" in l or "total_s" in l):
                    try:
                        j = json.loads(l); rec["core_s"] = j.get("core_s", j.get("total_s"))
                    except Exception:
                        pass
            if tool == "pointweave" and os.path.exists(stem + ".json"):
                try:
                    rec["pw_report"] = json.load(open(stem + ".json"))
                except Exception as e:
                    rec["pw_report_error"] = str(e)[:200]
            if rec["status"] == "ok":
                t1 = time.time()
                q = subprocess.run(["python3", P + "/metrics.py", "mesh", out, "--ref", m["ref"],
                                    "--json", stem + ".m.json"], stdout=subprocess.DEVNULL,
                                   stderr=open(stem + ".metrics.log", "w"))
                rec["metrics_s"] = round(time.time() - t1, 1)
                if q.returncode == 0 and os.path.exists(stem + ".m.json"):
                    rec["m"] = json.load(open(stem + ".m.json"))
                    if "error" in rec["m"]:
                        rec["status"] = "ok, " + rec["m"]["error"]
                else:
                    rec["status"] = "ok, metrics failed rc=%d" % q.returncode
            print("%-22s %-16s %-40s %6.1fs" % (m["case"], tool, rec["status"][:40], time.time() - t0), flush=True)
            with open(res, "a") as fh:
                fh.write(json.dumps(rec) + "\n")


if __name__ == "__main__":
    main()
