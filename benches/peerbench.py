"""Shared helpers of the peer-comparison scripts (compare_normals.py, compare_graph.py,
compare_param.py): GNU `time -v` parsing, machine-busy measurement and waiting for a quiet
machine, medians, table formatting and the machine description."""
import os
import platform
import re
import statistics
import subprocess
import json
import time


def parse_gnu_time(path):
    """Whole-process wall time (s), peak RSS (MB), CPU share (user+sys)/wall from `time -v`."""
    txt = open(path).read()
    res = {}
    m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", txt)
    if m:
        parts = [float(x) for x in m.group(1).split(":")]
        res["wall_s"] = sum(p * 60 ** i for i, p in enumerate(reversed(parts)))
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", txt)
    if m:
        res["peak_rss_mb"] = int(m.group(1)) / 1024
    u = re.search(r"User time \(seconds\): ([\d.]+)", txt)
    s = re.search(r"System time \(seconds\): ([\d.]+)", txt)
    if u and s and res.get("wall_s"):
        res["cpu_s"] = float(u.group(1)) + float(s.group(1))
        res["cpu_per_wall"] = res["cpu_s"] / max(res["wall_s"], 1e-9)
    m = re.search(r"Exit status: (\d+)", txt)
    if m:
        res["exit_status"] = int(m.group(1))
    return res


def busy_cpu_s():
    """CPU seconds the whole machine has been busy (all cores, from /proc/stat), or None."""
    try:
        with open("/proc/stat") as fh:
            f = [int(x) for x in fh.readline().split()[1:9]]
    except (OSError, ValueError):
        return None
    return (sum(f) - f[3] - f[4]) / os.sysconf("SC_CLK_TCK")


def wait_idle(max_wait, threshold=0.15, sample=2.0):
    """Waits (at most max_wait s) until the machine is busy for less than `threshold` cores over
    two consecutive `sample`-second windows; returns the seconds waited (None if not measurable)."""
    t0 = time.time()
    calm = 0
    while True:
        b0 = busy_cpu_s()
        time.sleep(sample)
        b1 = busy_cpu_s()
        if b0 is None or b1 is None:
            return None
        calm = calm + 1 if (b1 - b0) / sample < threshold else 0
        if calm >= 2 or time.time() - t0 >= max_wait:
            return time.time() - t0


def fmt(x, digits=3):
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    if x >= 100:
        return "%.0f" % x
    if x >= 10:
        return "%.1f" % x
    return ("%." + str(digits) + "f") % x


def get(d, path):
    for p in path.split("."):
        if not isinstance(d, dict) or d.get(p) is None:
            return None
        d = d[p]
    return d


def med(values):
    v = [x for x in values if x is not None]
    return statistics.median(v) if v else None


def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, capture_output=True, text=True, timeout=30).stdout.strip()
    except Exception:  # noqa: BLE001
        return ""


def machine_info():
    cpu = sh("lscpu | sed -n 's/^Model name: *//p'") or platform.processor()
    mem = sh("free -g | awk '/Mem:/ {print $2}'")
    return "%s, %s cores, %s GB RAM, %s %s" % (cpu, os.cpu_count(), mem, platform.system(), platform.release())


def run_timed(cmd, work, tag, threads, timeout):
    """Runs cmd under /usr/bin/time -v; returns (stdout, stderr, gnu-time dict). The dict's
    `others_cores` is the machine's busy CPU time during the run minus the run's own (user +
    sys), per wall second: about 0 on a quiet machine; on a timeout it holds `timeout` and
    `error`."""
    tfile = os.path.join(work, tag + ".time")
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), RAYON_NUM_THREADS=str(threads),
               OMP_WAIT_POLICY="PASSIVE")
    full = ["/usr/bin/time", "-v", "-o", tfile] + cmd
    b0, t0 = busy_cpu_s(), time.perf_counter()
    try:
        p = subprocess.run(full, capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, "timeout after %d s" % timeout, {"timeout": True, "error": "timeout after %d s" % timeout}
    b1, t1 = busy_cpu_s(), time.perf_counter()
    tm = parse_gnu_time(tfile) if os.path.exists(tfile) else {}
    if b0 is not None and b1 is not None and tm.get("cpu_s") is not None:
        tm["others_cores"] = max(0.0, (b1 - b0) - tm["cpu_s"]) / max(t1 - t0, 1e-9)
    if p.returncode != 0:
        tm["error"] = "exit %d: %s" % (p.returncode, (p.stderr or p.stdout).strip()[-800:])
    return p.stdout, p.stderr, tm


def last_json(text):
    """The whole text as a JSON object, else the last line that parses as one, else None."""
    if not text:
        return None
    try:
        v = json.loads(text)
        if isinstance(v, dict):
            return v
    except ValueError:
        pass
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                return json.loads(line)
            except ValueError:
                continue
    return None


def commit_info(repo):
    """The short commit of the checkout at `repo`, marked when the tree has uncommitted changes."""
    c = sh("git -C %s rev-parse --short HEAD" % repo)
    dirty = sh("git -C %s status --porcelain --untracked-files=no" % repo)
    return c + (" (+ uncommitted changes in the tree)" if dirty else "")


def write_results(json_path, results, md, md_path=None):
    """Writes the JSON results and (optionally) the markdown table, then prints the table."""
    with open(json_path, "w") as fh:
        json.dump(results, fh, indent=1)
    if md_path:
        with open(md_path, "w") as fh:
            fh.write(md)
    print(md)


def spacing_stats(V, ks=(20,), seed=0):
    """As shared/peers/bench.py: s = mean distance to the nearest neighbour and r<k> = mean distance
    to the k-th neighbour for each k of ks, on <= 50000 sample points (scipy cKDTree)."""
    import numpy as np
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    idx = rng.choice(len(V), min(len(V), 50000), replace=False)
    d, _ = cKDTree(V).query(V[idx], k=max(ks) + 1)
    out = {"s": float(d[:, 1].mean())}
    out.update({"r%d" % k: float(d[:, k].mean()) for k in ks})
    return out


def run_bounded(cmd, timeout):
    """Runs cmd in its own process group, killed as a whole on timeout; -> (rc or None, stdout,
    stderr, seconds)."""
    import signal

    t0 = time.time()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = p.communicate(timeout=timeout)
        rc = p.returncode
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        rc = None
    return rc, out, err, time.time() - t0

