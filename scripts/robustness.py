#!/usr/bin/env python3
"""Robustness bench (issue 9): every command over every input, one line of outcome each.

    scripts/robustness.py [--bin target/release/pointweave] [--out DIR] [--timeout 300]
                          [--jobs 1] [--synthetic] [--commands info,mesh,...] INPUT...

INPUT is a file or a folder (searched recursively: every file in it, whatever its extension, so
documentation, images and archives in a data folder are fed to the readers too). Files over
`--max-bytes` (20 MB) are listed and skipped: at a million points `smooth` alone takes minutes,
and those sizes are the memory benchmark's (docs/ROBUSTNESS.md). `--synthetic`
adds the degenerate and hostile cases of issue 9 (0-3 points, identical, collinear, coplanar,
duplicates, two clusters, 1e-9 / 1e9 / UTM-like scale, NaN, an empty file, a truncated PLY, a
header claiming 10^12 vertices, non-UTF-8 bytes), generated into the output folder.

Each case runs one command (render included: its PNG must be complete) with `--json -j 1` on one input, with a time limit, after a sentinel
file has been put where the output goes. Its outcome is one of:

  ok       exit 0, the JSON report on stdout parses, the output replaced the sentinel, re-reads
           with `pointweave info` (and `check` for meshes), keeps every input point where the
           command promises to (convert, normals, mesh, smooth), and loop indices are in range;
  error    a clear refusal: non-zero exit (1 or 2), a message on stderr without "panicked", the
           sentinel untouched and no temporary file left behind;
  PANIC    a panic message, or an exit by signal / code 101;
  HANG     the time limit passed (the process is killed);
  CORRUPT  exit 0 with an unreadable, missing or inconsistent output, or a failed run that
           touched the sentinel or left a temporary file.

Prints one line per case (outcome, seconds, peak RSS, command, input, first line of the error)
and a summary; exits 1 when any case is PANIC, HANG or CORRUPT. Only the standard library is
needed.
"""

import argparse
import concurrent.futures
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

SENTINEL = b"robustness sentinel: a failed run must not touch this file\n"

# command -> (output extension or None, extra arguments, keeps every input point?)
COMMANDS = {
    "info": (None, [], False),
    "convert": ("ply", [], True),
    "normals": ("ply", [], True),
    "check": (None, [], False),
    "graph-knn": ("ply", ["--kind", "knn"], False),
    "graph-cover": ("ply", ["--kind", "delaunay-cover"], False),
    "param": ("obj", [], False),
    "curve": ("obj", [], False),
    "boundary": ("json", [], False),
    "mesh": ("ply", [], True),
    "smooth": ("ply", [], True),
    "average": ("ply", [], False),
    "render": ("png", ["--size", "320x240"], False),
}
MESH_OUTPUTS = {"mesh", "param", "graph-cover"}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("inputs", nargs="*")
    p.add_argument("--bin", default=os.path.join(os.path.dirname(__file__), "..", "target", "release", "pointweave"))
    p.add_argument("--out", default="/tmp/pointweave-robustness")
    p.add_argument("--timeout", type=float, default=300.0)
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--synthetic", action="store_true")
    p.add_argument("--commands", default=",".join(COMMANDS))
    p.add_argument("--max-bytes", type=int, default=20_000_000,
                   help="skip larger inputs (default 20 MB: million-point files are the memory benchmark's)")
    return p.parse_args()


def run_measured(cmd, timeout):
    """Like run() but with the child's own peak RSS (wait4), in MB."""
    t0 = time.monotonic()
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        proc = subprocess.Popen(cmd, stdout=fo, stderr=fe, start_new_session=True)
        deadline = t0 + timeout
        timed_out = False
        while True:
            pid, status, ru = os.wait4(proc.pid, os.WNOHANG)
            if pid != 0:
                break
            if time.monotonic() > deadline:
                os.killpg(proc.pid, signal.SIGKILL)
                pid, status, ru = os.wait4(proc.pid, 0)
                timed_out = True
                break
            time.sleep(0.02)
        proc.returncode = 0  # keep Popen from reaping again
        code = os.waitstatus_to_exitcode(status)
        fo.seek(0)
        fe.seek(0)
        return code, fo.read(), fe.read(), time.monotonic() - t0, ru.ru_maxrss / 1024.0, timed_out


def info(binary, path):
    code, out, _, _, _, _ = run_measured([binary, "info", path, "--json", "-j", "1"], 120)
    if code != 0:
        return None
    try:
        return json.loads(out)
    except ValueError:
        return None


def first_line(b):
    s = b.decode("utf-8", "replace").strip().splitlines()
    return s[0][:160] if s else ""


def one_case(binary, name, path, out_root, timeout, in_info):
    ext, extra, keeps = COMMANDS[name]
    case_dir = os.path.join(out_root, "cases", f"{name}__{os.path.basename(path)}")
    shutil.rmtree(case_dir, ignore_errors=True)
    os.makedirs(case_dir)
    command = name.split("-")[0]
    cmd = [binary, command, path]
    if name == "average":
        cmd.append(path)
    out_path = None
    if ext:
        out_path = os.path.join(case_dir, "out." + ext)
        with open(out_path, "wb") as f:
            f.write(SENTINEL)
        cmd += [out_path] if command == "convert" else ["-o", out_path]
    cmd += extra + ["--json", "-j", "1"]
    code, out, err, secs, rss, timed_out = run_measured(cmd, timeout)
    msg = first_line(err)
    left = sorted(set(os.listdir(case_dir)) - {"out." + ext} if ext else os.listdir(case_dir))

    def verdict(outcome, why=""):
        return outcome, secs, rss, name, path, why or msg

    if timed_out:
        return verdict("HANG", f"killed after {timeout:.0f} s")
    if code == 101 or code < 0 or b"panicked" in err:
        return verdict("PANIC", msg or f"exit {code}")
    if code != 0:
        if code not in (1, 2) or not msg:
            return verdict("CORRUPT", f"exit {code} without a message")
        if out_path and open(out_path, "rb").read() != SENTINEL:
            return verdict("CORRUPT", "a failed run touched the existing output: " + msg)
        if left:
            return verdict("CORRUPT", f"a failed run left {left}: " + msg)
        return verdict("error")
    try:
        report = json.loads(out)
    except ValueError:
        return verdict("CORRUPT", "exit 0 but stdout is not one JSON object")
    if left:
        return verdict("CORRUPT", f"temporary files left: {left}")
    if not out_path:
        return verdict("ok", "")
    data = open(out_path, "rb").read()
    if data == SENTINEL:
        return verdict("CORRUPT", "exit 0 but the output was not written")
    if ext == "png":
        if not data.startswith(b"\x89PNG\r\n\x1a\n") or b"IEND" not in data[-16:]:
            return verdict("CORRUPT", "the PNG output is not a complete PNG file")
        return verdict("ok", f"{len(data)} bytes of PNG")
    if ext == "json":
        try:
            loops = json.loads(data)
        except ValueError:
            return verdict("CORRUPT", "the JSON output does not parse")
        n = in_info["points"] if in_info else None
        for loop in loops.get("loops", []):
            if n is not None and any(not (0 <= i < n) for i in loop["indices"]):
                return verdict("CORRUPT", "a loop index is out of range")
        return verdict("ok", f"{len(loops.get('loops', []))} loops")
    back = info(binary, out_path)
    if back is None:
        return verdict("CORRUPT", "the output does not re-read with `pointweave info`")
    why = f"{back['points']} points, {back['triangles']} triangles, {back['edges']} edges"
    if keeps and in_info and back["points"] != in_info["points"]:
        return verdict("CORRUPT", f"{in_info['points']} points in, {back['points']} out")
    if name in MESH_OUTPUTS and back["triangles"] > 0:
        c, o, _, _, _, _ = run_measured([binary, "check", out_path, "--json", "-j", "1"], 120)
        if c != 0:
            return verdict("CORRUPT", "the mesh output does not pass `pointweave check`")
        t = json.loads(o)
        why += f", manifold {t['edge_manifold'] and t['vertex_manifold']}, genus {t['genus']}"
        if name == "mesh" and not (t["edge_manifold"] and t["vertex_manifold"]):
            return verdict("CORRUPT", "the mesh is not manifold: " + why)
    del report
    return verdict("ok", why)


def write_xyz(path, pts):
    with open(path, "w") as f:
        for p in pts:
            f.write(" ".join(repr(float(c)) if math.isfinite(c) else ("nan" if c != c else "inf") for c in p) + "\n")


def synthetic_cases(folder):
    """The degenerate and hostile inputs of issue 9, written as files; returns their paths."""
    os.makedirs(folder, exist_ok=True)
    rng = random.Random(9)
    paths = []

    def sphere(n):
        pts = []
        for i in range(n):  # Fibonacci sphere, deterministic and even
            z = 1 - 2 * (i + 0.5) / n
            r = math.sqrt(1 - z * z)
            a = i * math.pi * (3 - math.sqrt(5))
            pts.append((r * math.cos(a), r * math.sin(a), z))
        return pts

    def disc(n):
        pts = []
        while len(pts) < n:
            x, y = rng.uniform(-1, 1), rng.uniform(-1, 1)
            if x * x + y * y <= 1:
                pts.append((x, y, 0.1 * (x * x - y * y)))
        return pts

    def add(name, pts=None, raw=None):
        p = os.path.join(folder, name)
        if raw is not None:
            with open(p, "wb") as f:
                f.write(raw)
        else:
            write_xyz(p, pts)
        paths.append(p)

    base = disc(2000)
    for n in (0, 1, 2, 3):
        add(f"points-{n}.xyz", base[:n])
    add("identical.xyz", [(1.0, 2.0, 3.0)] * 500)
    add("collinear.xyz", [(t, 2 * t, -t) for t in (i / 499 for i in range(500))])
    add("coplanar.xyz", [(x, y, 0.0) for x, y, _ in base])
    add("duplicates.xyz", base + base[:200])
    add("two-clusters.xyz", base[:1000] + [(x + 1e3, y, z) for x, y, z in base[1000:]])
    add("scale-1e-9.xyz", [(x * 1e-9, y * 1e-9, z * 1e-9) for x, y, z in base])
    add("scale-1e9.xyz", [(x * 1e9, y * 1e9, z * 1e9) for x, y, z in base])
    add("utm-offset.xyz", [(x + 5e5, y + 5e6, z + 300) for x, y, z in base])
    add("nan.xyz", base[:7] + [(float("nan"), 0.0, 0.0)] + base[8:])
    add("inf.xyz", base[:7] + [(float("inf"), 0.0, 0.0)] + base[8:])
    add("sphere.xyz", sphere(3000))
    add("sphere-duplicates.xyz", sphere(3000) + sphere(3000)[:300])
    add("sphere-1e9-utm.xyz", [(x * 1e3 + 5e5, y * 1e3 + 5e6, z * 1e3) for x, y, z in sphere(3000)])
    add("empty.ply", raw=b"")
    add("empty.xyz", raw=b"")
    head = b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
    add("truncated.ply", raw=head + bytes(12 * 50 + 5))
    add("huge-count.ply", raw=head.replace(b"100", b"1000000000000") + bytes(120))
    add("huge-count.off", raw=b"OFF\n1000000000000 0 0\n0 0 0\n")
    add("non-utf8.xyz", raw=b"0 0 0\n1 0 0\n\xff\xfe 1 0\n")
    add("bad-face.off", raw=b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99999999999999999999999\n")
    add("not-a-cloud.obj", raw=b"hello world\n" * 10)
    return paths


def main():
    a = parse_args()
    binary = os.path.abspath(a.bin)
    commands = [c for c in a.commands.split(",") if c]
    for c in commands:
        if c not in COMMANDS:
            sys.exit(f"unknown command {c!r}; known: {', '.join(COMMANDS)}")
    os.makedirs(a.out, exist_ok=True)
    inputs = []
    for i in a.inputs:
        if os.path.isdir(i):
            for root, _, files in os.walk(i):
                inputs += [os.path.join(root, f) for f in sorted(files)]
        else:
            inputs.append(i)
    if a.synthetic:
        inputs += synthetic_cases(os.path.join(a.out, "synthetic"))
    inputs = sorted(set(inputs), key=lambda p: (os.path.getsize(p), p))
    skipped = [p for p in inputs if os.path.getsize(p) > a.max_bytes]
    inputs = [p for p in inputs if os.path.getsize(p) <= a.max_bytes]
    infos = {p: info(binary, p) for p in inputs}
    jobs = [(c, p) for p in inputs for c in commands]
    counts = {}
    t0 = time.monotonic()
    print(f"# {len(jobs)} cases: {len(commands)} commands × {len(inputs)} inputs "
          f"({len(skipped)} skipped, over {a.max_bytes} bytes); limit {a.timeout:.0f} s each", flush=True)
    for p in skipped:
        print(f"# skipped (larger than --max-bytes): {p}", flush=True)
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = [pool.submit(one_case, binary, c, p, a.out, a.timeout, infos[p]) for c, p in jobs]
        for f in futures:
            outcome, secs, rss, name, path, why = f.result()
            counts[outcome] = counts.get(outcome, 0) + 1
            print(f"{outcome:<7} {secs:7.2f}s {rss:7.0f}MB  {name:<11} {path}  {why}", flush=True)
    bad = sum(counts.get(k, 0) for k in ("PANIC", "HANG", "CORRUPT"))
    summary = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    print(f"# {len(jobs)} cases in {time.monotonic() - t0:.0f} s: {summary}; "
          f"{'FAIL' if bad else 'zero panics, hangs or corrupt outputs'}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
