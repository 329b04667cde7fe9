#!/usr/bin/env python3
"""genus3.py OUTDIR [--n 20000] [--seed 0] [--res 0.012] [--noise_sp 0.1]

Closed genus-3 surface with known ground truth: the smooth union (polynomial smin, k = 0.1) of
three tori (R = 1, r = 0.3) centred at x = -1.7, 0, 1.7 in the z = 0 plane.  Neighbouring core
circles cross, but the lens between them is covered by the tubes, so the solid has exactly
three holes (genus 3).  f(p) = smin(t1, t2, t3) < 0 inside, |grad f| ~ 1 (SDF-like).

Reference mesh: skimage marching cubes of f on a grid of spacing --res, vertices projected onto
f = 0 by Newton steps, oriented outwards; its topology is checked (closed, manifold, genus 3).
Points: area-weighted samples of the reference mesh projected onto f = 0 (roughly uniform),
normals = grad f / |grad f| (outward).

Writes (T = genus3_n<N>):
  T.clean.ply        ASCII PLY, x y z nx ny nz (clean samples)
  T_sp<noise_sp>.ply ASCII PLY, same points + isotropic Gaussian noise sigma = noise_sp x mean NN
                     spacing, true normals (same order); skipped with --noise_sp 0
  genus3_ref.ply     reference mesh (binary PLY with vertex normals, meshkit writer)
  T.json             description (genus, sigma, spacing, topology of the reference)
"""
import argparse
import json
import os
import sys

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, "/work/shared/peers")
import meshkit as mk  # noqa: E402

R, RT, K = 1.0, 0.3, 0.1
CX = (-1.7, 0.0, 1.7)


def torus(P, cx):
    dx, y, z = P[:, 0] - cx, P[:, 1], P[:, 2]
    rxy = np.maximum(np.sqrt(dx * dx + y * y), 1e-12)
    q = rxy - R
    rho = np.maximum(np.sqrt(q * q + z * z), 1e-12)
    d = rho - RT
    G = np.stack([q / rho * dx / rxy, q / rho * y / rxy, z / rho], 1)
    return d, G


def smin(a, Ga, b, Gb):
    h = np.clip(0.5 + 0.5 * (b - a) / K, 0.0, 1.0)
    s = b * (1 - h) + a * h - K * h * (1 - h)
    G = Gb * (1 - h)[:, None] + Ga * h[:, None]
    return s, G


def f_grad(P):
    d, G = torus(P, CX[0])
    for c in CX[1:]:
        d2, G2 = torus(P, c)
        d, G = smin(d, G, d2, G2)
    return d, G


def project(P, it=10):
    for _ in range(it):
        f, G = f_grad(P)
        P = P - (f / np.maximum((G * G).sum(1), 1e-18))[:, None] * G
    return P


def ref_mesh(res):
    from skimage.measure import marching_cubes
    lo = np.array([CX[0] - R - RT - 0.1, -R - RT - 0.1, -RT - 0.1])
    hi = -lo
    axes = [np.arange(lo[i], hi[i] + res / 2, res) for i in range(3)]
    F = np.empty([len(a) for a in axes])
    Y, Z = np.meshgrid(axes[1], axes[2], indexing="ij")
    for i, x in enumerate(axes[0]):  # slab by slab (memory)
        P = np.stack([np.full(Y.size, x), Y.ravel(), Z.ravel()], 1)
        F[i] = f_grad(P)[0].reshape(Y.shape)
    V, T, _, _ = marching_cubes(F, 0.0, spacing=(res, res, res))
    V = project(V + lo)
    T = T.astype(np.int64)
    # orient outwards: face normals along +grad f
    c = V[T].mean(1)
    fn = mk.face_normals(V, T)
    if (np.einsum("ij,ij->i", fn, f_grad(c)[1]) < 0).mean() > 0.5:
        T = T[:, [0, 2, 1]]
    return V, T


def write_ascii_ply(path, P, N):
    with open(path, "w") as fh:
        fh.write("ply\nformat ascii 1.0\nelement vertex %d\n" % len(P))
        fh.write("".join("property float %s\n" % p for p in ("x", "y", "z", "nx", "ny", "nz")))
        fh.write("end_header\n")
        np.savetxt(fh, np.hstack([P, N]), fmt="%.8g")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir")
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--res", type=float, default=0.012)
    ap.add_argument("--noise_sp", type=float, default=0.1)
    a = ap.parse_args()
    os.makedirs(a.outdir, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    V, T = ref_mesh(a.res)
    topo = mk.topology(V, T)
    assert topo["closed"] and topo["edge_manifold"] and topo["vertex_manifold"], topo
    assert topo["components"] == 1 and topo["genus"] == 3, topo
    mk.write_ply(os.path.join(a.outdir, "genus3_ref.ply"), V, T, mk.vertex_normals(V, T))
    # area-weighted samples on the mesh, then onto f = 0
    A = 0.5 * np.linalg.norm(mk.face_normals(V, T), axis=1)
    fi = rng.choice(len(T), a.n, p=A / A.sum())
    r1, r2 = rng.uniform(size=a.n), rng.uniform(size=a.n)
    s = np.sqrt(r1)
    P = ((1 - s)[:, None] * V[T[fi, 0]] + (s * (1 - r2))[:, None] * V[T[fi, 1]]
         + (s * r2)[:, None] * V[T[fi, 2]])
    P = project(P)
    f, G = f_grad(P)
    N = G / np.linalg.norm(G, axis=1, keepdims=True)
    d, _ = cKDTree(P).query(P, k=2)
    sp = float(d[:, 1].mean())
    lo, hi, diag = mk.bbox(P)
    tag = "genus3_n%d" % a.n
    write_ascii_ply(os.path.join(a.outdir, tag + ".clean.ply"), P, N)
    info = {"shape": "genus3", "genus": 3, "boundary_loops": 0, "closed": True, "n": a.n, "seed": a.seed,
            "analytic": {"type": "implicit", "f": "smin_k(t1,t2,t3), t_i = torus SDF (R=%g, r=%g) at x=%s, "
                         "polynomial smin k=%g" % (R, RT, list(CX), K)},
            "max_abs_f_points": float(np.abs(f).max()), "mean_nn_spacing": sp, "diag": diag,
            "bbox": [lo.tolist(), hi.tolist()], "clean": tag + ".clean.ply", "reference": "genus3_ref.ply",
            "reference_topology": {k: topo[k] for k in ("V", "F", "components", "closed", "boundary_loops",
                                                         "euler_characteristic", "genus", "watertight")}}
    if a.noise_sp > 0:
        sigma = a.noise_sp * sp
        Q = P + rng.normal(0, sigma, P.shape)
        ntag = "%s_sp%g" % (tag, a.noise_sp)
        write_ascii_ply(os.path.join(a.outdir, ntag + ".ply"), Q, N)
        info.update(file=ntag + ".ply", sigma=sigma, noise_rel=sigma / diag, noise_mode="iso")
    with open(os.path.join(a.outdir, tag + ".json"), "w") as fh:
        json.dump(info, fh, indent=1)
    print(json.dumps(info["reference_topology"]), "spacing %.5g" % sp, "max|f| %.2e" % info["max_abs_f_points"])


if __name__ == "__main__":
    main()
