"""Tests of the Python package: every function on small synthetic inputs, compared with what the
command-line tool gives on the same data (the CLI is `target/release/pointweave` of this
repository, or $POINTWEAVE_BIN)."""

import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import pointweave as pw

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("POINTWEAVE_BIN", os.path.join(REPO, "target", "release", "pointweave"))
    if not os.path.exists(path):
        pytest.fail(f"the CLI to compare with is missing: {path} (cargo build --release -p pointweave-cli)")
    return path


def run(cli, *args):
    r = subprocess.run([cli, *map(str, args), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def cli_error(cli, *args):
    r = subprocess.run([cli, *map(str, args)], capture_output=True, text=True)
    assert r.returncode != 0
    return r.stderr.strip()


def disc(n=3000, seed=0):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-1, 1, (2 * n, 2))
    xy = xy[(xy**2).sum(1) < 1][:n]
    return np.c_[xy, 0.1 * (xy[:, 0] ** 2 - xy[:, 1] ** 2)]


def sphere(n=2000):
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    a = i * np.pi * (3 - np.sqrt(5))
    return np.c_[r * np.cos(a), r * np.sin(a), z]


def write_xyz(path, p):
    np.savetxt(path, p, fmt="%.17g")


def test_read_and_write_round_trip_in_every_format(tmp_path, cli):
    p = disc(500)
    n = pw.normals(p)
    colors = (np.abs(p) * 255).astype(np.uint8)
    faces, _ = pw.mesh(p)
    for name in ["a.ply", "b.obj", "c.off", "d.xyz", "e.pcd", "f.stl", "g.las"]:
        path = tmp_path / name
        with_faces = name.endswith((".ply", ".obj", ".off", ".stl"))
        pw.write(path, p, normals=None if name.endswith((".off", ".stl", ".las")) else n,
                 faces=faces if with_faces else None)
        back = pw.read(path)
        info = run(cli, "info", path)
        assert back["points"].shape[0] == info["points"], name
        if name.endswith(".stl"):  # STL stores triangles with their own corners (welded on reading)
            assert back["faces"].shape == faces.shape
            continue
        tol = 1e-6 if name.endswith((".xyz", ".las", ".pcd")) else 0.0
        np.testing.assert_allclose(back["points"], p, atol=tol, err_msg=name)
        if with_faces:
            np.testing.assert_array_equal(back["faces"], faces, err_msg=name)
            assert info["triangles"] == len(faces)
    pw.write(tmp_path / "h.ply", p, colors=colors, ascii=True)
    back = pw.read(tmp_path / "h.ply")
    np.testing.assert_array_equal(back["colors"], colors)
    assert "ascii" in (tmp_path / "h.ply").read_bytes()[:40].decode()


def test_float32_and_strided_input_give_the_float64_result():
    p = disc(800)
    ref = pw.normals(p)
    np.testing.assert_array_equal(pw.normals(np.asfortranarray(p)), ref)
    n32 = pw.normals(p.astype(np.float32))
    assert np.abs(np.abs((n32 * ref).sum(1)) - 1).max() < 1e-4


def test_normals_match_the_cli(tmp_path, cli):
    p = sphere(1500)
    write_xyz(tmp_path / "s.xyz", p)
    run(cli, "normals", tmp_path / "s.xyz", "-o", tmp_path / "n.ply")
    np.testing.assert_allclose(pw.normals(p), pw.read(tmp_path / "n.ply")["normals"], atol=1e-12)
    out = pw.normals(p)
    assert np.allclose(np.linalg.norm(out, axis=1), 1)
    assert ((out * p).sum(1) > 0).all() or ((out * p).sum(1) < 0).all()  # one consistent side
    towards = pw.normals(p, viewpoint=(0, 0, 0))
    assert ((towards * p).sum(1) < 0).all()


def test_check_matches_the_cli(tmp_path, cli):
    p = sphere(1000)
    faces, _ = pw.mesh(p, method="snap")
    pw.write(tmp_path / "m.ply", p, faces=faces)
    report = pw.check(p, faces)
    cli_report = run(cli, "check", tmp_path / "m.ply")
    for key, value in report.items():
        assert cli_report[key] == value, key
    assert report["closed"] and report["genus"] == 0 and report["edge_manifold"]


def test_boundary_loops_match_the_cli(tmp_path, cli):
    p = disc(4000, seed=3)
    write_xyz(tmp_path / "d.xyz", p)
    run(cli, "boundary", tmp_path / "d.xyz", "-o", tmp_path / "loops.json")
    want = json.loads((tmp_path / "loops.json").read_text())
    got = pw.boundary_loops(p)
    assert len(got["loops"]) == len(want["loops"]) == 1
    for g, w in zip(got["loops"], want["loops"]):
        np.testing.assert_array_equal(g["indices"], w["indices"])
        assert g["kind"] == w["kind"] == "outer" and g["closed"]
        assert abs(g["length"] - w["length"]) < 1e-9
    np.testing.assert_array_equal(got["boundary_points"], want["boundary_points"])
    assert pw.boundary_loops(sphere(2000))["loops"] == []


@pytest.mark.parametrize("shape,method,expected", [("disc", "auto", "meshless"), ("sphere", "auto", "snap"),
                                                    ("disc", "holes", "holes")])
def test_mesh_matches_the_cli(tmp_path, cli, shape, method, expected):
    p = disc(3000) if shape == "disc" else sphere(3000)
    write_xyz(tmp_path / "in.xyz", p)
    cli_report = run(cli, "mesh", tmp_path / "in.xyz", "-o", tmp_path / "out.ply", "--method", method)
    faces, report = pw.mesh(p, method=method)
    np.testing.assert_array_equal(faces, pw.read(tmp_path / "out.ply")["faces"])
    assert report["method"] == cli_report["method"] == expected
    assert report["points_used"] == cli_report["points_used"]
    assert report["topology"] == cli_report["topology"]
    t = report["topology"]
    assert t["edge_manifold"] and t["vertex_manifold"]
    assert (t["boundary_loops"], t["genus"]) == ((1, 0) if shape == "disc" else (0, 0))


def test_smooth_matches_the_cli_and_meets_its_budget(tmp_path, cli):
    rng = np.random.default_rng(5)
    clean = sphere(3000)
    noisy = clean + rng.normal(0, 0.01, clean.shape)
    write_xyz(tmp_path / "n.xyz", noisy)
    for budget, flags in [({}, []), ({"sigma": 0.01}, ["--sigma", "0.01"]),
                          ({"max_deviation": 0.02}, ["--max-deviation", "0.02"])]:
        cli_report = run(cli, "smooth", tmp_path / "n.xyz", "-o", tmp_path / "s.ply", *flags)
        out, report = pw.smooth(noisy, **budget)
        np.testing.assert_allclose(out, pw.read(tmp_path / "s.ply")["points"], atol=1e-12)
        assert report["lambda"] == cli_report["lambda"]
        assert report["sse"] == pytest.approx(cli_report["sse"], rel=1e-12)
        assert report["roughness_after"] < report["roughness_before"]
    out, report = pw.smooth(noisy, sigma=0.01)
    assert report["target_met"]
    err_before = np.abs(np.linalg.norm(noisy, axis=1) - 1).mean()
    err_after = np.abs(np.linalg.norm(out, axis=1) - 1).mean()
    assert err_after < 0.5 * err_before
    out, report = pw.smooth(noisy, max_deviation=0.02)
    assert np.linalg.norm(out - noisy, axis=1).max() <= 0.02 * (1 + 1e-6)
    centroid, _ = pw.smooth(noisy, lam=float("inf"))
    np.testing.assert_allclose(centroid, np.broadcast_to(noisy.mean(0), noisy.shape), atol=1e-9)
    faces, _ = pw.mesh(clean, method="snap")
    smoothed_mesh, report = pw.smooth(noisy, faces=faces)
    assert report["kind"] == "mesh" and smoothed_mesh.shape == noisy.shape


def test_smooth_fixed_points_data_weights_and_minimal_surface_match_the_cli(tmp_path, cli):
    rng = np.random.default_rng(9)
    noisy = sphere(2000) + rng.normal(0, 0.01, (2000, 3))
    write_xyz(tmp_path / "n.xyz", noisy)
    fixed = np.arange(0, 2000, 7)
    weights = rng.uniform(0.5, 2.0, 2000)
    (tmp_path / "fixed.txt").write_text("\n".join(map(str, fixed)) + "\n")
    (tmp_path / "w.txt").write_text("\n".join(f"{w:.17g}" for w in weights) + "\n")
    cli_report = run(cli, "smooth", tmp_path / "n.xyz", "-o", tmp_path / "s.ply", "--sigma", "0.01",
                     "--fixed", tmp_path / "fixed.txt", "--data-weights", tmp_path / "w.txt")
    out, report = pw.smooth(noisy, sigma=0.01, fixed=fixed, data_weights=weights)
    np.testing.assert_allclose(out, pw.read(tmp_path / "s.ply")["points"], atol=1e-12)
    assert report["lambda"] == cli_report["lambda"] and report["target_met"]
    assert report["fixed_points"] == len(fixed)
    np.testing.assert_array_equal(out[fixed], noisy[fixed])
    with pytest.raises(pw.PointweaveError, match="fixed point 2000 does not exist"):
        pw.smooth(noisy, fixed=[2000])
    with pytest.raises(pw.PointweaveError, match="point 3 has data weight"):
        pw.smooth(noisy, data_weights=np.where(np.arange(2000) == 3, -1.0, 1.0))
    # A bumped disc relaxes towards the minimal surface spanning its boundary: the area drops.
    p = disc(1500)
    faces, _ = pw.mesh(p)
    bumpy = p.copy()
    bumpy[:, 2] = 0.2 * (1 - (p[:, 0] ** 2 + p[:, 1] ** 2))
    pw.write(tmp_path / "b.ply", bumpy, faces=faces)
    cli_report = run(cli, "smooth", tmp_path / "b.ply", "-o", tmp_path / "f.ply", "--minimal-surface")
    flat, report = pw.smooth(bumpy, faces=faces, minimal_surface=True)
    np.testing.assert_allclose(flat, pw.read(tmp_path / "f.ply")["points"], atol=1e-12)
    assert report["iterations"] == cli_report["iterations"] and report["stop"] == cli_report["stop"]
    assert report["area_after"] < report["area_before"]
    with pytest.raises(pw.PointweaveError, match="minimal_surface applies to meshes"):
        pw.smooth(bumpy, minimal_surface=True)
    with pytest.raises(pw.PointweaveError, match="minimal_surface takes no budget"):
        pw.smooth(bumpy, faces=faces, sigma=0.01, minimal_surface=True)


def test_parameterize_matches_the_cli(tmp_path, cli):
    p = disc(2000)
    faces, _ = pw.mesh(p)
    pw.write(tmp_path / "m.ply", p, faces=faces)
    cli_report = run(cli, "param", tmp_path / "m.ply", "-o", tmp_path / "uv.ply")
    uv, report = pw.parameterize(p, faces)
    back = subprocess.run([cli, "convert", tmp_path / "uv.ply", tmp_path / "uv.obj"], capture_output=True)
    assert back.returncode == 0
    vt = np.array([[float(x) for x in line.split()[1:3]]
                   for line in (tmp_path / "uv.obj").read_text().splitlines() if line.startswith("vt ")])
    np.testing.assert_allclose(uv, vt, atol=1e-6)
    assert report["flipped_triangles"] == cli_report["flipped_triangles"] == 0
    radius = np.linalg.norm(uv, axis=1)
    assert radius.max() <= 1 + 1e-12
    assert report["boundary_vertices"] == cli_report["boundary_vertices"]


def test_errors_carry_the_cli_message(tmp_path, cli):
    few = disc(10)
    write_xyz(tmp_path / "few.xyz", few)
    cli_message = cli_error(cli, "mesh", tmp_path / "few.xyz", "-o", tmp_path / "o.ply")
    with pytest.raises(pw.PointweaveError) as e:
        pw.mesh(few)
    assert cli_message.endswith(str(e.value)), (cli_message, str(e.value))
    bad = disc(500)
    bad[7, 1] = np.nan
    with pytest.raises(pw.PointweaveError, match="point 7 has a non-finite coordinate"):
        pw.boundary_loops(bad)
    with pytest.raises(pw.PointweaveError, match=r"\(n, 3\)"):
        pw.normals(np.zeros((10, 2)))
    with pytest.raises(pw.PointweaveError, match="refers to vertex 99"):
        pw.check(disc(10), np.array([[0, 1, 99]]))
    with pytest.raises(pw.PointweaveError, match="method must be"):
        pw.mesh(disc(100), method="poisson")
    with pytest.raises(pw.PointweaveError, match="at most one"):
        pw.smooth(disc(100), sigma=0.1, sse=1.0)
    with pytest.raises(pw.PointweaveError, match="found 0 boundary loops"):
        faces, _ = pw.mesh(sphere(1000), method="snap")
        pw.parameterize(sphere(1000), faces)
    with pytest.raises(pw.PointweaveError, match="No such file"):
        pw.read(tmp_path / "missing.ply")
    assert issubclass(pw.PointweaveError, ValueError)


def test_work_runs_without_the_gil():
    # The main thread records when it runs while a worker is inside a long native call; with the
    # GIL held for the call it could not run at all inside the call's interval.
    p = disc(150000, seed=9)
    span = {}
    done = threading.Event()

    def work():
        span["start"] = time.perf_counter()
        pw.normals(p)
        span["end"] = time.perf_counter()
        done.set()

    ticks = []
    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
    t.join()
    start, end = span["start"] + 0.02, span["end"] - 0.02
    assert end - start > 0.05, "the call is too short to tell"
    inside = sum(start < x < end for x in ticks)
    assert inside > 100, f"{inside} main-thread ticks during a {end - start:.2f} s call"


def test_the_docstring_example_runs():
    import doctest

    failures, tried = doctest.testmod(pw)
    assert tried > 0 and failures == 0


def test_render_matches_the_cli_image(tmp_path, cli):
    p = sphere(2000)
    faces, _ = pw.mesh(p, method="snap")
    img = pw.render(p, faces, size=(200, 150), view="front")
    assert img.shape == (150, 200, 3) and img.dtype == np.uint8
    drawn = (img != 255).any(axis=2).mean()
    assert abs(drawn - np.pi * (0.45 * 150) ** 2 / (200 * 150)) < 0.02
    pw.write(tmp_path / "s.ply", p, faces=faces)
    run(cli, "render", tmp_path / "s.ply", "-o", tmp_path / "s.png", "--size", "200x150", "--view", "front")
    import zlib
    data = (tmp_path / "s.png").read_bytes()
    # Decode the CLI's PNG (8-bit RGB, one IDAT stream) without extra packages and compare.
    chunks, i = b"", 8
    while i < len(data):
        n = int.from_bytes(data[i:i + 4], "big")
        if data[i + 4:i + 8] == b"IDAT":
            chunks += data[i + 8:i + 8 + n]
        i += 12 + n
    raw = zlib.decompress(chunks)
    stride = 200 * 3
    rows, prev = [], bytearray(stride)
    for y in range(150):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - 3] if x >= 3 else 0
            b = prev[x]
            c = prev[x - 3] if x >= 3 else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    cli_img = np.frombuffer(b"".join(rows), dtype=np.uint8).reshape(150, 200, 3)
    np.testing.assert_array_equal(img, cli_img)
    loops = [l["indices"] for l in pw.boundary_loops(disc(2000))["loops"]]
    over = pw.render(disc(2000), loops=loops, view="top", size=(200, 150))
    amber = (over[:, :, 0] > 200) & (over[:, :, 1] > 120) & (over[:, :, 1] < 200) & (over[:, :, 2] < 60)
    assert amber.sum() > 50
    with pytest.raises(pw.PointweaveError, match="view must be one of"):
        pw.render(p, view="sideways")
