#!/usr/bin/env python3
"""Compare `pointweave mesh` (interpolating triangulation, holes kept open) with Open3D ball
pivoting, PCL greedy projection and CGAL advancing front on a height-field disc with holes of
known topology.

    compare_mesh.py [--size small|big] [--n N] [--holes H] [--seed 7] [--runs 1] [--threads 2]
                    [--out results.json] [--markdown table.md] [--work DIR] [--regen]
                    [--pointweave BIN] [--source REPO] [--only pointweave,o3d_bpa,pcl_gp3,cgal_afront]
                    [--timeout 1800] [--wait-idle SECONDS] [--no-pause-fuzz]
                    [--ref auto|yes|no] [--ref-timeout 300] [--metrics-timeout 1800]

Modelled on compare_boundary.py (whose cloud generator is reused) and the helpers of
peerbench.py (timed runner, GNU time parsing, tables). In short:

* Test cloud: compare_boundary.make_cloud, i.e. the jittered sunflower height field
  z = 0.2 sin(2x) cos(2y) over the unit disc with the first H circular holes of
  compare_boundary.HOLES, true (upward) normals, seed 7, no noise. --size big (default):
  n = 1,000,000 spiral points, 4 holes; --size small: n = 20000, 4 holes; --n/--holes override.
  Written once as WORK/<name>.ply (binary float32 x y z nx ny nz; pointweave, Open3D and PCL read
  it) and WORK/<name>.pts.ply (float32 x y z only, for CGAL), reused unless --regen.
  Spacing statistics as shared/peers/bench.py: s = mean distance to the nearest neighbour and
  r20 = mean distance to the 20th neighbour, on <= 50000 sample points (scipy cKDTree).
* Reference surface (for the optional distance metrics): the 2D alpha shape (alpha = 3 spacings,
  spacing = sqrt(pi/n), as compare_boundary's ground truth) of the points' xy, lifted to the
  points (triangles oriented upwards) -> WORK/<name>.ref.ply. It has the holes cut open.
* Tools, each a fresh process under /usr/bin/time -v (peerbench.run_timed, wrapped in
  `timeout -k 10 T` so a timed-out tool is killed with its children) with
  OMP_NUM_THREADS = RAYON_NUM_THREADS = threads:
    - pointweave   pointweave mesh IN.ply -o OUT.ply --json -j T     (method auto; the --json
                   report is kept; core time = its timings.mesh: without reading and writing)
    - o3d_bpa      python3 run_open3d.py bpa IN.ply OUT.ply --radii 1.5s,3s,6s (the file's normals;
                   as bench.py, the radii are passed as numbers computed from s; core = core_s)
    - pcl_gp3      run_pcl.sh gp3 IN.ply OUT.ply radius 2*r20 mu 2.5 (the file's normals;
                   core = the wall time of pcl_gp3_surface alone, OUT.ply.time; the wrapper
                   also converts PLY -> PCD and VTK -> PLY)
    - cgal_afront  cgal_afront PTS.ply OUT.off (points only; core = its total_s)
* Fuzzing jobs: before every timed run `ps aux --sort=-%cpu | head` is recorded, then every
  process whose command line contains "fuzz" (cargo-fuzz, libFuzzer targets, fuzz/ builds...;
  `pgrep -afi fuzz`, this script's own process and ancestors excluded) gets SIGSTOP, and SIGCONT
  right after the run (try/finally, atexit and SIGTERM/SIGINT/SIGHUP handlers: never left
  stopped). --no-pause-fuzz disables this. The scoring runs with them resumed.
* Scores: `shared/peers/metrics.py mesh OUT --json M.json --no-selfint` (topology: faces,
  boundary loops, Euler characteristic, edge/vertex manifold, components, referenced vertices;
  triangle quality). With the reference (--ref yes, or auto: always for n <= 100000, else tried
  once with a --ref-timeout limit and skipped for the other tools if it is exceeded) a second
  call adds the two-sided distances (fractions of the reference bbox diagonal).
  Points used = input points that are referenced vertices of the output (output vertices
  matched to the input within 0.01 s); extra vertices = referenced vertices that are no input
  point. Right topology = edge- and vertex-manifold, boundary loops = H + 1, Euler
  characteristic = 1 - H and all input points used.
* --runs R rounds (default 1), each runs every tool once; timings are medians; the speed
  ratio (peer wall / pointweave wall) is computed within a round, then the median taken.
  Scores come from round 1.
"""
import argparse
import atexit
import datetime
import json
import os
import platform
import signal
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from peerbench import spacing_stats, run_bounded, wait_idle, fmt, get, med, sh, machine_info, run_timed, last_json, commit_info, write_results, parse_gnu_time  # noqa: E402
from compare_boundary import HOLES, make_cloud, write_ply, read_ply_xyz  # noqa: E402

PEERS = "/work/shared/peers"
CGAL_BIN = "/work/peers-build/cgal"
REPO = os.path.dirname(HERE)
sys.path.insert(0, PEERS)
import meshkit as mk  # noqa: E402

TOOLS = ["pointweave", "o3d_bpa", "pcl_gp3", "cgal_afront"]
NAMES = {"pointweave": "pointweave mesh", "o3d_bpa": "Open3D ball pivoting", "pcl_gp3": "PCL greedy projection",
         "cgal_afront": "CGAL advancing front"}
SIZES = {"small": (20000, 4), "big": (1000000, 4)}
BPA_RADII = (1.5, 3.0, 6.0)  # multiples of s (bench.py o3d_bpa)
GP3_RADIUS, GP3_MU = 2.0, 2.5  # radius in r20, mu (bench.py pcl_gp3)


# --------------------------------------------------------------------------- pausing fuzz jobs
GUARDIAN = r"""
import os, signal, sys, time
owner, path = int(sys.argv[1]), sys.argv[2]
def state(pid):
    try:
        with open("/proc/%d/stat" % pid) as fh:
            return fh.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return None
while os.path.exists("/proc/%d" % owner) and state(owner) not in ("Z", "X", None):
    time.sleep(0.5)
try:
    pids = [int(x) for x in open(path).read().split()]
except (OSError, ValueError):
    pids = []
for pid in pids:
    if state(pid) in ("T", "t"):
        try:
            os.kill(pid, signal.SIGCONT)
        except OSError:
            pass
try:
    os.remove(path)
except OSError:
    pass
"""


def proc_state(pid):
    try:
        with open("/proc/%d/stat" % pid) as fh:
            return fh.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return None


class FuzzPause:
    """SIGSTOPs the processes whose command line matches `pattern` (pgrep -i) for the duration of a
    timed run and SIGCONTs them afterwards. The pids stopped are also written to `pidfile`, which a
    small guardian process (started with the first pause) reads to resume them should this script
    die without running its own handlers (SIGKILL)."""

    SIGS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)

    def __init__(self, enabled, pattern="fuzz", pidfile=None):
        self.enabled = enabled
        self.pattern = pattern
        self.pidfile = pidfile
        self.guardian = None
        self.stopped = []  # [(pid, cmdline)]
        self.history = []

    @staticmethod
    def _ancestors():
        pids, pid = {os.getpid()}, os.getpid()
        while pid > 1:
            try:
                with open("/proc/%d/stat" % pid) as fh:
                    pid = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                break
            pids.add(pid)
        return pids

    def _candidates(self):
        try:
            out = subprocess.run(["pgrep", "-afi", self.pattern], capture_output=True, text=True, timeout=30).stdout
        except Exception:  # noqa: BLE001
            return []
        mine = self._ancestors()
        if self.guardian is not None:
            mine.add(self.guardian.pid)
        res = []
        for line in out.splitlines():
            pid, _, cmd = line.partition(" ")
            try:
                pid = int(pid)
            except ValueError:
                continue
            if pid in mine or proc_state(pid) in (None, "Z", "X"):
                continue
            res.append((pid, cmd))
        return res

    def _write_pidfile(self):
        if self.pidfile:
            with open(self.pidfile + ".tmp", "w") as fh:
                fh.write(" ".join(str(p) for p, _ in self.stopped))
            os.replace(self.pidfile + ".tmp", self.pidfile)

    def _start_guardian(self):
        if self.guardian is None and self.pidfile:
            self._write_pidfile()
            self.guardian = subprocess.Popen([sys.executable, "-c", GUARDIAN, str(os.getpid()), self.pidfile],
                                             start_new_session=True, stdin=subprocess.DEVNULL,
                                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def pause(self):
        if not self.enabled:
            return []
        self._start_guardian()
        done = {p for p, _ in self.stopped}
        for _ in range(6):  # rescan: a job may have started a child meanwhile
            new = [(p, c) for p, c in self._candidates() if p not in done]
            if not new:
                break
            old = signal.pthread_sigmask(signal.SIG_BLOCK, self.SIGS)  # record and stop atomically
            try:
                for pid, cmd in new:
                    self.stopped.append((pid, cmd))
                    done.add(pid)
                    self._write_pidfile()
                    try:
                        os.kill(pid, signal.SIGSTOP)
                    except (ProcessLookupError, PermissionError):
                        pass
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)
            time.sleep(0.3)
        rec = [{"pid": p, "cmd": c[:200]} for p, c in self.stopped]
        self.history.append(rec)
        if rec:
            print("    paused %s" % " ".join(str(r["pid"]) for r in rec), file=sys.stderr, flush=True)
        return rec

    def resume(self):
        if not self.stopped:
            return
        old = signal.pthread_sigmask(signal.SIG_BLOCK, self.SIGS)
        try:
            left = [p for p, _ in reversed(self.stopped)]
            for _ in range(10):
                for pid in left:
                    try:
                        os.kill(pid, signal.SIGCONT)
                    except (ProcessLookupError, PermissionError):
                        pass
                time.sleep(0.05)
                left = [p for p in left if proc_state(p) in ("T", "t")]
                if not left:
                    break
            print("    resumed %s%s" % (" ".join(str(p) for p, _ in self.stopped),
                                       (" (STILL STOPPED: %s)" % left) if left else ""), file=sys.stderr, flush=True)
            self.stopped = []
            self._write_pidfile()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


PAUSER = FuzzPause(False)


def _descendants(root):
    """Pids of all descendants of root (from /proc)."""
    kids = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open("/proc/%s/stat" % d) as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
            kids.setdefault(ppid, []).append(int(d))
    out, todo = [], [root]
    while todo:
        for c in kids.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _on_signal(signum, frame):  # noqa: ARG001
    """Resume the paused jobs, stop the tool being timed (and its children), then exit."""
    PAUSER.resume()
    for pid in _descendants(os.getpid()):
        try:
            os.kill(pid, signal.SIGTERM)
        except (ProcessLookupError, PermissionError):
            pass
    raise SystemExit(128 + signum)


# --------------------------------------------------------------------------- cloud, spacing, reference


def alpha_mesh_xy(V, alpha):
    """Triangles of the 2D alpha shape of V's xy (circumradius <= alpha), oriented upwards."""
    from scipy.spatial import Delaunay

    xy = V[:, :2]
    tri = Delaunay(xy).simplices.astype(np.int64)
    a, b, c = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    ab, bc, ca = np.hypot(*(a - b).T), np.hypot(*(b - c).T), np.hypot(*(c - a).T)
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        kept = (cross != 0) & (ab * bc * ca / (2 * np.abs(cross)) <= alpha)
    t, cr = tri[kept], cross[kept]
    t[cr < 0] = t[cr < 0][:, [0, 2, 1]]
    return t


def write_pts_ply(path, V):
    arr = np.asarray(V, dtype="<f4")
    hdr = "ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(arr)
    hdr += "property float x\nproperty float y\nproperty float z\nend_header\n"
    with open(path, "wb") as fh:
        fh.write(hdr.encode())
        fh.write(np.ascontiguousarray(arr).tobytes())


def prepare(a, work):
    name = "disc_n%d_h%d_s%d" % (a.n, a.holes, a.seed)
    base = os.path.join(work, name)
    files = {"inp": base + ".ply", "pts": base + ".pts.ply", "ref": base + ".ref.ply", "meta": base + ".meta.json"}
    if a.regen or not all(os.path.exists(f) for f in files.values()):
        t = time.time()
        pts, _, normals = make_cloud(a.n, HOLES[:a.holes], a.seed, False)
        write_ply(files["inp"], pts, normals)
        P = read_ply_xyz(files["inp"])  # the float32 values every tool sees
        write_pts_ply(files["pts"], P)
        t1 = time.time()
        F = alpha_mesh_xy(P, 3.0 * np.sqrt(np.pi / a.n))
        mk.write_ply(files["ref"], P, F)
        meta = dict(spacing_stats(P), points=int(len(P)), ref_faces=int(len(F)))
        with open(files["meta"], "w") as fh:
            json.dump(meta, fh, indent=1)
        print("generated %s: %d points (cloud %.1f s, reference %d faces %.1f s)" % (
            files["inp"], len(P), t1 - t, len(F), time.time() - t1), file=sys.stderr, flush=True)
    with open(files["meta"]) as fh:
        meta = json.load(fh)
    C = dict(files, name=name, meta=meta, n=a.n, holes=HOLES[:a.holes], s=meta["s"], r20=meta["r20"],
             points=read_ply_xyz(files["inp"]))
    return C


# --------------------------------------------------------------------------- scoring


def metrics(out, mjson, ref, timeout):
    cmd = ["python3", os.path.join(PEERS, "metrics.py"), "mesh", out, "--json", mjson, "--no-selfint"]
    if ref:
        cmd += ["--ref", ref]
    rc, so, se, dt = run_bounded(cmd, timeout)
    res = {"cmd": " ".join(cmd), "seconds": round(dt, 1)}
    if rc is None:
        res["error"] = "timeout after %d s" % timeout
    elif rc != 0:
        res["error"] = "exit %d: %s" % (rc, (se or so).strip()[-500:])
    elif os.path.exists(mjson):
        with open(mjson) as fh:
            res["m"] = json.load(fh)
    return res


def points_used(out, C):
    """Input points referenced by the output mesh (output vertices matched within 0.01 s)."""
    from scipy.spatial import cKDTree

    g = mk.load(out)
    if not g.is_mesh:
        return {"input_points_used": 0, "extra_vertices": 0, "input_points": len(C["points"])}
    used = np.unique(np.asarray(g.F, dtype=np.int64))
    tol = 0.01 * C["s"]
    d, idx = cKDTree(C["points"]).query(np.asarray(g.V, dtype=np.float64)[used], distance_upper_bound=tol)
    ok = np.isfinite(d) & (d <= tol)
    return {"input_points_used": int(len(np.unique(idx[ok]))), "extra_vertices": int((~ok).sum()),
            "input_points": int(len(C["points"])), "match_tol": tol}


def topology_ok(m, pu, holes):
    if not m or m.get("error"):
        return False
    return bool(m.get("edge_manifold") and m.get("vertex_manifold") and m.get("boundary_loops") == holes + 1
                and m.get("euler_characteristic") == 1 - holes
                and pu and pu.get("input_points_used") == pu.get("input_points"))


# --------------------------------------------------------------------------- running
def tool_cmd(tool, a, C, out):
    s, r20 = C["s"], C["r20"]
    if tool == "pointweave":
        return [a.pointweave, "mesh", C["inp"], "-o", out, "--json", "-j", str(a.threads)]
    if tool == "o3d_bpa":
        return ["python3", os.path.join(PEERS, "run_open3d.py"), "bpa", C["inp"], out,
                "--radii", ",".join("%.6g" % (f * s) for f in BPA_RADII)]
    if tool == "pcl_gp3":
        return [os.path.join(PEERS, "run_pcl.sh"), "gp3", C["inp"], out, "radius", "%.6g" % (GP3_RADIUS * r20),
                "mu", "%g" % GP3_MU]
    if tool == "cgal_afront":
        return [os.path.join(CGAL_BIN, "cgal_afront"), C["pts"], out]
    raise ValueError(tool)


def timed(cmd, a, work, tag):
    """ps check, pause the fuzz jobs, optional idle wait, the timed run; the jobs are resumed after."""
    info = {"ps_before": sh("ps aux --sort=-%cpu | head -n 8")}
    try:
        info["paused"] = PAUSER.pause()
        if a.wait_idle > 0:
            info["waited_for_idle_s"] = wait_idle(a.wait_idle)
        info["load1_before"] = os.getloadavg()[0]
        so, se, tm = run_timed(["timeout", "-k", "10", str(a.timeout)] + cmd, work, tag, a.threads, a.timeout + 60)
    finally:
        PAUSER.resume()
    if tm.get("exit_status") in (124, 137) or tm.get("timeout"):
        tm["timeout"] = True
        tm["error"] = "timeout after %d s" % a.timeout
    return so, se, tm, info


def run_round(r, a, C, work, tools, state):
    res = {}
    first = r == 0
    for tool in tools:
        ext = "off" if tool == "cgal_afront" else "ply"
        out = os.path.join(work, "%s.%s.r%d.%s" % (C["name"], tool, r, ext))
        for f in (out, out + ".time"):
            if os.path.exists(f):
                os.remove(f)
        cmd = tool_cmd(tool, a, C, out)
        tag = "%s.%s.r%d" % (C["name"], tool, r)
        print("  round %d %-11s running: %s" % (r + 1, tool, " ".join(cmd)), file=sys.stderr, flush=True)
        so, se, tm, info = timed(cmd, a, work, tag)
        entry = dict(info, cmd=" ".join(cmd), out=out, process=tm)
        ok = "error" not in tm and os.path.exists(out)
        if tool == "pointweave":
            rep = last_json(so)
            if rep:
                entry["report"] = rep
                entry["core_s"] = get(rep, "timings.mesh")
        else:
            rep = last_json(se)
            if rep:
                entry["peer_report"] = rep
                entry["core_s"] = rep.get("core_s", rep.get("total_s"))
            if tool == "pcl_gp3" and os.path.exists(out + ".time"):
                pt = parse_gnu_time(out + ".time")
                entry["core_s"] = pt.get("wall_s")
                entry["core_peak_rss_mb"] = pt.get("peak_rss_mb")
            if se and not ok:
                entry["stderr_tail"] = se.strip()[-800:]
        if not ok and "error" not in tm:
            tm["error"] = "no output file"
        st = tm.get("error")
        print("  round %d %-11s wall %s core %s RSS %s MB %s" % (
            r + 1, tool, fmt(tm.get("wall_s")), fmt(entry.get("core_s")), fmt(tm.get("peak_rss_mb")),
            ("FAILED: " + str(st)[:300]) if st else ""), file=sys.stderr, flush=True)
        if first and ok:
            mj = out + ".metrics.json"
            entry["metrics"] = metrics(out, mj, None, a.metrics_timeout)
            try:
                entry["points_used"] = points_used(out, C)
            except Exception as e:  # noqa: BLE001
                entry["points_used"] = {"error": str(e)[:300]}
            want_ref = a.ref == "yes" or (a.ref == "auto" and (C["n"] <= 100000 or not state.get("ref_too_slow")))
            if want_ref:
                rt = a.metrics_timeout if (a.ref == "yes" or C["n"] <= 100000) else a.ref_timeout
                entry["metrics_ref"] = metrics(out, out + ".metrics_ref.json", C["ref"], rt)
                if entry["metrics_ref"].get("error", "").startswith("timeout"):
                    state["ref_too_slow"] = True
            m = get(entry, "metrics.m")
            entry["right_topology"] = topology_ok(m, entry.get("points_used"), len(C["holes"]))
            print("  round %d %-11s scored: F %s loops %s chi %s nm e/v %s/%s used %s/%s -> %s (%s s%s)" % (
                r + 1, tool, get(m, "F"), get(m, "boundary_loops"), get(m, "euler_characteristic"),
                get(m, "nonmanifold_edges"), get(m, "nonmanifold_vertices"),
                get(entry, "points_used.input_points_used"), get(entry, "points_used.input_points"),
                "right topology" if entry["right_topology"] else "WRONG topology",
                get(entry, "metrics.seconds"),
                ", ref %s s%s" % (get(entry, "metrics_ref.seconds"), " " + entry["metrics_ref"]["error"]
                                  if get(entry, "metrics_ref.error") else "") if entry.get("metrics_ref") else ""),
                file=sys.stderr, flush=True)
        res[tool] = entry
    return res


# --------------------------------------------------------------------------- summary
def summarize(rounds, tools):
    s = {}
    for t in tools:
        e = {"wall_s": med([get(rd, t + ".process.wall_s") for rd in rounds if not get(rd, t + ".process.error")]),
             "core_s": med([get(rd, t + ".core_s") for rd in rounds if not get(rd, t + ".process.error")]),
             "peak_rss_mb": med([get(rd, t + ".process.peak_rss_mb") for rd in rounds]),
             "cpu_per_wall": med([get(rd, t + ".process.cpu_per_wall") for rd in rounds])}
        if t != "pointweave" and "pointweave" in tools:
            for kind, path in (("wall", "process.wall_s"), ("core", "core_s")):
                rs = []
                for rd in rounds:
                    p, o = get(rd, t + "." + path), get(rd, "pointweave." + path)
                    bad = get(rd, t + ".process.error") or get(rd, "pointweave.process.error")
                    rs.append(p / o if p is not None and o and not bad else None)
                e["ratio_%s" % kind] = med(rs)
                e["ratios_%s" % kind] = rs
        s[t] = e
    return s


def markdown(meta, s, rounds, tools):
    r0 = rounds[0] if rounds else {}
    H = meta["holes_count"]
    L = ["| | |", "|---|---|"]
    for key in ("machine", "date", "commit", "binary", "input", "points", "parameters", "threads", "runs", "load",
                "fuzz"):
        L.append("| %s | %s |" % (key, meta.get(key)))
    L += ["", "Expected: manifold, %d boundary loops (H + 1), χ = %d (1 - H), all %d points used. Wall = whole "
          "process (medians over rounds), core = the tool's own timing of the algorithm, ratio = peer wall / "
          "pointweave wall (within a round, median)." % (H + 1, 1 - H, meta["points"]), "",
          "| tool | wall s | core s | max RSS MB | faces | boundary loops | χ | components | manifold e/v "
          "(non-manifold edges/vertices) | points used | right topology | speed ratio |",
          "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---|---:|"]
    for t in tools:
        e0, e = r0.get(t) or {}, s[t]
        m = get(e0, "metrics.m") or {}
        pu = e0.get("points_used") or {}
        err = get(e0, "process.error")
        mer = get(e0, "metrics.error")
        name = NAMES[t] + (" (TIMEOUT)" if get(e0, "process.timeout") else " (FAILED)" if err else "")
        man = "—"
        if m:
            man = "%s/%s (%d/%d)" % ("yes" if m.get("edge_manifold") else "NO", "yes" if m.get("vertex_manifold")
                                     else "NO", m.get("nonmanifold_edges", 0), m.get("nonmanifold_vertices", 0))
        used = "—"
        if pu.get("input_points") is not None:
            used = "%d / %d" % (pu["input_points_used"], pu["input_points"])
            if pu.get("extra_vertices"):
                used += " (+%d extra)" % pu["extra_vertices"]
        right = "—" if err else ("yes" if e0.get("right_topology") else "NO" + (" (metrics failed)" if mer else ""))
        ratio = "1" if t == "pointweave" else ("%.2f" % e["ratio_wall"] if e.get("ratio_wall") else "—")
        L.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            name, fmt(e["wall_s"]) if not err else fmt(get(e0, "process.wall_s")), fmt(e["core_s"]),
            "%.0f" % e["peak_rss_mb"] if e["peak_rss_mb"] else "—", m.get("F", "—"), m.get("boundary_loops", "—"),
            m.get("euler_characteristic", "—"), m.get("components", "—"), man, used, right, ratio))
    refrows = [(t, get(r0, t + ".metrics_ref.m"), get(r0, t + ".metrics_ref.error")) for t in tools
               if get(r0, t + ".metrics_ref")]
    if refrows:
        L += ["", "Distances to the reference (alpha-shape triangulation of the points, holes open), ‰ of its bbox "
              "diagonal: acc = mean output→ref, cmp = mean ref→output, H = two-sided Hausdorff.", "",
              "| tool | acc ‰ | cmp ‰ | max out→ref ‰ | max ref→out ‰ | H ‰ | flipped vs ref % | metrics s |",
              "|---|---:|---:|---:|---:|---:|---:|---:|"]
        for t, m, er in refrows:
            if er or not m:
                L.append("| %s | %s ||||||  |" % (NAMES[t], er or "no result"))
                continue
            L.append("| %s | %.4f | %.4f | %.3f | %.3f | %.3f | %s | %s |" % (
                NAMES[t], 1000 * m["d_out_ref_mean"], 1000 * m["d_ref_out_mean"], 1000 * m["d_out_ref_max"],
                1000 * m["d_ref_out_max"], 1000 * m["hausdorff"],
                fmt(100 * m["flipped_vs_ref_frac"], 2) if m.get("flipped_vs_ref_frac") is not None else "—",
                get(r0, t + ".metrics_ref.seconds")))
    rep = get(r0, "pointweave.report")
    if rep:
        sol = rep.get("solver") or {}
        L += ["", "pointweave report (round 1): method %s, points used %s, dropped %s, virtual points %s "
              "(discarded %s, outside %s), holes %d (not laid out %s, abandoned %s), edge flips %s, flipped "
              "against normals %s, peak memory %.0f MB; solver %s (%s; %s unknowns, backward error %s); "
              "timings %s." % (
                  rep.get("method"), rep.get("points_used"), rep.get("points_dropped"), rep.get("virtual_points"),
                  rep.get("virtual_discarded"), rep.get("virtual_outside"), len(rep.get("holes") or []),
                  rep.get("holes_not_laid_out"), rep.get("holes_abandoned"), rep.get("edge_flips"),
                  rep.get("flipped_against_normals"), (rep.get("peak_memory_bytes") or 0) / 2 ** 20,
                  sol.get("method"), sol.get("reason"), sol.get("unknowns"),
                  "%.2g" % sol["backward_error"] if sol.get("backward_error") is not None else "—",
                  ", ".join("%s %s s" % (k, fmt(v)) for k, v in (rep.get("timings") or {}).items())),
              "", "pointweave stages (s): " + ", ".join("%s %s" % (k, fmt(v)) for k, v in
                                                         (rep.get("stages") or {}).items()) + "."]
    oc = [(get(e, "process.others_cores"), t, i + 1) for i, rd in enumerate(rounds) for t, e in rd.items()
          if get(e, "process.others_cores") is not None]
    if oc:
        L += ["", "Other processes during the runs (cores, machine busy CPU minus the run's own, per wall s): %s." %
              ", ".join("%s r%d %.2f" % (t, r, v) for v, t, r in oc)]
    fails = ["%s r%d: %s" % (t, i + 1, str(get(e, "process.error"))[:200]) for i, rd in enumerate(rounds)
             for t, e in rd.items() if get(e, "process.error")]
    if fails:
        L += ["", "Failed runs: " + "; ".join(fails) + "."]
    return "\n".join(L) + "\n"


# --------------------------------------------------------------------------- main
def main():
    global PAUSER
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", choices=sorted(SIZES), default="big")
    ap.add_argument("--n", type=int, help="spiral points before the holes (overrides --size)")
    ap.add_argument("--holes", type=int, help="number of holes, at most %d (overrides --size)" % len(HOLES))
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="results.json")
    ap.add_argument("--markdown")
    ap.add_argument("--work", default="/tmp/compare_mesh", help="scratch folder: clouds, outputs, metrics")
    ap.add_argument("--regen", action="store_true", help="regenerate the cloud even if in WORK")
    ap.add_argument("--pointweave", default=os.path.join(REPO, "target/release/pointweave"))
    ap.add_argument("--source", default=REPO, help="git checkout the binary was built from (commit in the report)")
    ap.add_argument("--only", help="comma-separated subset of " + ",".join(TOOLS))
    ap.add_argument("--timeout", type=int, default=1800, help="seconds per timed process")
    ap.add_argument("--wait-idle", type=float, default=0, metavar="SECONDS",
                    help="after pausing the fuzz jobs, wait up to this long for an idle machine")
    ap.add_argument("--no-pause-fuzz", action="store_true", help="do not SIGSTOP fuzzing processes during runs")
    ap.add_argument("--fuzz-pattern", default="fuzz", help="pgrep -i pattern of the processes paused during runs")
    ap.add_argument("--ref", choices=["auto", "yes", "no"], default="auto",
                    help="distances to the reference mesh (auto: always if n <= 100000, else within --ref-timeout)")
    ap.add_argument("--ref-timeout", type=int, default=300)
    ap.add_argument("--metrics-timeout", type=int, default=1800)
    a = ap.parse_args()
    n0, h0 = SIZES[a.size]
    a.n = a.n or n0
    a.holes = h0 if a.holes is None else a.holes
    if not 0 <= a.holes <= len(HOLES):
        raise SystemExit("--holes: 0..%d" % len(HOLES))
    tools = TOOLS if not a.only else [t for t in TOOLS if t in a.only.split(",")]
    for tool in ("/usr/bin/time", a.pointweave if "pointweave" in tools else None):
        if tool and not os.path.exists(tool):
            raise SystemExit("missing %s" % tool)
    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)

    PAUSER = FuzzPause(not a.no_pause_fuzz, a.fuzz_pattern, os.path.join(work, ".paused_pids"))
    atexit.register(PAUSER.resume)
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, _on_signal)

    C = prepare(a, work)
    pw = os.path.abspath(a.pointweave)
    meta = {
        "machine": machine_info(),
        "date": datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "commit": commit_info(a.source),
        "binary": "%s (%s, built %s, sha256 %s...)" % (pw, sh("%s --version" % pw),
                                                      sh("date -r %s '+%%Y-%%m-%%d %%H:%%M:%%S %%Z'" % pw),
                                                      sh("sha256sum %s | cut -c1-16" % pw)),
        "input": "%s (height-field disc z = 0.2 sin 2x cos 2y, jittered sunflower n=%d, seed %d, %d holes, no "
                 "noise, true normals)" % (C["inp"], a.n, a.seed, a.holes),
        "points": len(C["points"]),
        "holes_count": a.holes,
        "holes": [{"centre": list(c), "radius": r} for c, r in C["holes"]],
        "spacing": {"s": C["s"], "r20": C["r20"], "sqrt_pi_over_n": float(np.sqrt(np.pi / a.n))},
        "parameters": "pointweave mesh defaults (method auto); BPA radii %s (1.5s, 3s, 6s; s = %.5g); GP3 radius "
                      "%.5g (2 r20) mu %g; CGAL afront defaults (radius_ratio_bound 5, beta 0.52)" % (
                          ", ".join("%.5g" % (f * C["s"]) for f in BPA_RADII), C["s"], GP3_RADIUS * C["r20"], GP3_MU),
        "threads": "OMP_NUM_THREADS=RAYON_NUM_THREADS=%d, OMP_WAIT_POLICY=PASSIVE; pointweave -j %d; timeout %d s "
                   "per process" % (a.threads, a.threads, a.timeout),
        "runs": a.runs,
        "load": "load average before: %s" % " ".join("%.1f" % x for x in os.getloadavg()),
        "reference": "%s (%d faces)" % (C["ref"], C["meta"]["ref_faces"]),
        "versions": {"numpy": np.__version__, "python": platform.python_version(),
                     "open3d": sh("python3 -c 'import open3d; print(open3d.__version__)'"),
                     "pcl": sh("dpkg-query -W -f='${Version}' pcl-tools"),
                     "cgal": sh("dpkg-query -W -f='${Version}' libcgal-dev")},
    }
    rounds = []
    state = {}
    try:
        for r in range(a.runs):
            rounds.append(run_round(r, a, C, work, tools, state))
    finally:
        PAUSER.resume()
    paused = sorted({(p["pid"], p["cmd"][:80]) for h in PAUSER.history for p in h})
    meta["fuzz"] = ("paused during each timed run (SIGSTOP/SIGCONT): " + "; ".join("%d %s" % x for x in paused)
                    if paused else ("no fuzz process found" if PAUSER.enabled else "not paused (--no-pause-fuzz)"))
    meta["paused_processes"] = [{"pid": p, "cmd": c} for p, c in paused]
    meta["load"] += ", after: %s" % " ".join("%.1f" % x for x in os.getloadavg())
    s = summarize(rounds, tools)
    write_results(a.out, {"meta": meta, "summary": s, "rounds": rounds}, markdown(meta, s, rounds, tools), a.markdown)


if __name__ == "__main__":
    main()
