"""pointweave: point cloud processing with linear algebra and graph theory, from numpy.

Points are ``(n, 3)`` arrays of float64 or float32 (float32 and non-contiguous arrays are
converted once to C-contiguous float64, which the library computes in; a C-contiguous float64
array is used without a copy). Faces are ``(m, 3)`` integer arrays of vertex indices. Every
function releases the GIL while it works, and its results do not depend on the number of
threads. A problem with the input raises :class:`PointweaveError` (a ``ValueError``) whose message
is the one the command-line tool prints.

>>> import numpy as np, pointweave as pw
>>> rng = np.random.default_rng(0)
>>> xy = rng.uniform(-1, 1, (4000, 2)); xy = xy[(xy ** 2).sum(1) < 1]
>>> cloud = np.c_[xy, 0.1 * xy[:, 0] ** 2]
>>> faces, report = pw.mesh(cloud)
>>> report["topology"]["boundary_loops"], report["method"]
(1, 'meshless')
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _native
from ._native import PointweaveError, __version__

__all__ = [
    "PointweaveError",
    "__version__",
    "read",
    "write",
    "normals",
    "check",
    "boundary_loops",
    "mesh",
    "smooth",
    "parameterize",
    "render",
]


def _points(a: Any, what: str = "points") -> np.ndarray:
    a = np.asarray(a)
    if a.ndim != 2 or a.shape[1] != 3:
        raise PointweaveError(f"{what} must be an (n, 3) array, got shape {a.shape}")
    if a.dtype not in (np.float64, np.float32):
        raise PointweaveError(f"{what} must be float64 or float32, got {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.float64)


def _faces(f: Any) -> np.ndarray:
    f = np.asarray(f)
    if f.ndim != 2 or f.shape[1] != 3:
        raise PointweaveError(f"faces must be an (m, 3) array, got shape {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        raise PointweaveError(f"faces must hold integer indices, got {f.dtype}")
    if f.size and (f.min() < 0 or f.max() > np.iinfo(np.uint32).max):
        raise PointweaveError("face indices must be in 0 .. 2^32 - 1")
    return np.ascontiguousarray(f, dtype=np.uint32)


def read(path: str) -> Dict[str, Any]:
    """Reads a point cloud or mesh: PLY, OBJ, OFF, STL, XYZ (.xyz .txt .csv .pts .pwn), PCD, LAS/LAZ.

    Returns a dict with ``points`` (n, 3) float64, ``normals`` (n, 3) float64 or None, ``colors``
    (n, 3) uint8 or None, ``faces`` (m, 3) uint32 or None (polygons fan-triangulated), ``edges``
    (e, 2) uint32 or None, and ``polylines`` (a list of ``{"indices", "closed"}``).
    """
    return _native.read(str(path))


def write(
    path: str,
    points: Any,
    normals: Any = None,
    colors: Any = None,
    faces: Any = None,
    ascii: bool = False,
) -> None:
    """Writes points with optional normals, colours (uint8) and faces; the format comes from the
    extension. The file is written to a temporary name and renamed, so a failed write never
    leaves a partial file or truncates an existing one."""
    p = _points(points)
    n = None if normals is None else _points(normals, "normals")
    c = None if colors is None else np.ascontiguousarray(colors, dtype=np.uint8)
    f = None if faces is None else _faces(faces)
    for what, a in (("normals", n), ("colors", c)):
        if a is not None and a.shape != p.shape:
            raise PointweaveError(f"{what} must have the shape of points {p.shape}, got {a.shape}")
    _native.write(str(path), p, n, c, f, ascii)


def normals(
    points: Any, k: int = 16, orient: str = "mst", viewpoint: Optional[Sequence[float]] = None
) -> np.ndarray:
    """Unit normals by PCA on the k nearest neighbours (adaptive scale), oriented consistently by
    minimum-spanning-tree propagation (``orient="mst"``), towards ``viewpoint``
    (``orient="viewpoint"``), or not at all (``"none"``). Returns (n, 3) float64."""
    if viewpoint is not None and orient == "mst":
        orient = "viewpoint"
    vp = None if viewpoint is None else tuple(float(x) for x in viewpoint)
    return _native.normals(_points(points), int(k), orient, vp)


def check(vertices: Any, faces: Any, weld: str = "exact") -> Dict[str, Any]:
    """The topology report of a triangle mesh, with the keys of ``pointweave check --json``:
    manifoldness, boundary loops, components, Euler characteristic, genus, orientation, ...
    ``weld``: merge bit-identical positions first (``"exact"``), positions equal in float32
    (``"f32"``), or nothing (``"none"``)."""
    return _native.check(_points(vertices, "vertices"), _faces(faces), weld)


def boundary_loops(points: Any, normals: Any = None, k: Optional[int] = None) -> Dict[str, Any]:
    """Boundary points and closed, ordered boundary loops of a point cloud (thesis chapter 5).

    Returns a dict: ``loops`` is a list of ``{"indices": uint32 array (input indices in order,
    the first not repeated), "closed": bool, "kind": "outer" | "hole" | "open", "length": float,
    "confidence": float}``, outer loop first; ``boundary_points`` the indices of every loop
    vertex; ``k`` the neighbourhood size used; ``guaranteed_hole_radius`` the smallest hole
    radius the detection is guaranteed to find. A closed cloud gives no loops.
    """
    n = None if normals is None else _points(normals, "normals")
    return _native.boundary_loops(_points(points), n, None if k is None else int(k))


def mesh(
    points: Any,
    normals: Any = None,
    method: str = "auto",
    k: int = 16,
    weights: str = "mean-value",
    voxel_size: Optional[float] = None,
    resolution: Optional[float] = None,
) -> Tuple[np.ndarray, Dict[str, Any]]:
    """Interpolating triangulation: every vertex is an input point, in input order.

    ``method``: ``"meshless"`` (disc-like clouds, thesis chapter 6), ``"holes"`` (disc-like with
    holes kept open, chapter 7), ``"snap"`` (closed clouds of any genus: a closed, manifold mesh,
    chapter 8), or ``"auto"`` (holes, or snap when the cloud has no boundary). ``k`` and
    ``weights`` apply to the parameterization methods, ``voxel_size`` (absolute) or
    ``resolution`` (in spacings) to snapping. Returns ``(faces, report)``: faces (m, 3) uint32
    indexing the input points, and a dict with ``method``, ``points_used``, ``topology`` (the
    keys of :func:`check`) and per-stage seconds.
    """
    n = None if normals is None else _points(normals, "normals")
    return _native.mesh(_points(points), n, method, int(k), weights, voxel_size, resolution)


def smooth(
    points: Any,
    faces: Any = None,
    sigma: Any = "auto",
    sse: Optional[float] = None,
    lam: Optional[float] = None,
    max_deviation: Optional[float] = None,
    laplacian: str = "isotropic",
    k: Optional[int] = None,
    fixed_boundary: bool = False,
    fixed: Any = None,
    data_weights: Any = None,
    minimal_surface: bool = False,
) -> Tuple[np.ndarray, Dict[str, Any]]:
    """The smoothest points within a deviation budget (Tikhonov regularization of the graph
    Laplacian, thesis chapter 9), as ``pointweave smooth``.

    The budget is one of: ``sigma`` (the noise level per coordinate; ``"auto"``, the default,
    estimates it), ``sse`` (the sum of squared deviations), ``lam`` (λ itself, ``float("inf")``
    for the limit), ``max_deviation`` (every point within this distance of its data). A point
    cloud is smoothed on its k-nearest-neighbour graph (reciprocal weights); with ``faces``, a
    mesh on its 1-rings (mean value weights), its boundary kept if ``fixed_boundary``.
    ``k`` defaults to the library's (10). ``fixed``: indices of points held where they are;
    ``data_weights``: one positive weight per point (how strongly it is held to its data).
    ``laplacian="feature"`` preserves creases. ``minimal_surface=True`` (with ``faces``, no
    budget) returns the discrete minimal surface spanning the mesh's boundary instead. Returns
    ``(smoothed points (n, 3), report)``; the report holds λ, the SSE reached and its target, the
    maximum deviation, roughness before and after, the fixed points, and the solver (for a
    minimal surface: the steps, why it stopped and the area before and after).
    """
    budgets = [b for b in (sse, lam, max_deviation) if b is not None]
    if sigma == "auto" or sigma is None:
        s = None
    elif budgets:
        raise PointweaveError("give at most one of sigma, sse, lam and max_deviation")
    else:
        s = float(sigma)
    f = None if faces is None else _faces(faces)
    fx = None
    if fixed is not None:
        fx = np.asarray(fixed).reshape(-1)
        if fx.size and not np.issubdtype(fx.dtype, np.integer):
            raise PointweaveError(f"fixed must hold integer point indices, got {fx.dtype}")
        if fx.size and (fx.min() < 0 or fx.max() > np.iinfo(np.uint32).max):
            raise PointweaveError("fixed point indices must be in 0 .. 2^32 - 1")
        fx = np.ascontiguousarray(fx, dtype=np.uint32)
    w = None
    if data_weights is not None:
        w = np.ascontiguousarray(np.asarray(data_weights, dtype=np.float64).reshape(-1))
    return _native.smooth(
        _points(points),
        f,
        s,
        None if sse is None else float(sse),
        None if lam is None else float(lam),
        None if max_deviation is None else float(max_deviation),
        laplacian,
        None if k is None else int(k),
        bool(fixed_boundary),
        fx,
        w,
        bool(minimal_surface),
    )


def parameterize(
    vertices: Any,
    faces: Any,
    weights: str = "mean-value",
    border: str = "circle",
    spacing: str = "chord",
) -> Tuple[np.ndarray, Dict[str, Any]]:
    """Convex combination map of a disc mesh (one boundary loop) onto a circle or square
    (thesis chapter 3), as ``pointweave param``. ``weights``: tutte, reciprocal, cotangent,
    mean-value, shape-preserving. Returns ``(uv (n, 2) float64, report)`` with the flipped
    triangles, the faces reoriented and the angle/area distortion."""
    return _native.parameterize(_points(vertices, "vertices"), _faces(faces), weights, border, spacing)


def render(
    points: Any,
    faces: Any = None,
    normals: Any = None,
    loops: Optional[Sequence[Any]] = None,
    view: str = "iso",
    size: Tuple[int, int] = (1024, 768),
    shading: str = "flat",
    wireframe: bool = False,
    point_radius: Optional[float] = None,
) -> np.ndarray:
    """A headless render, as ``pointweave render`` draws it, returned as an ``(height, width, 3)``
    uint8 RGB array (show it with matplotlib's ``imshow``, save it with any image library).

    Without ``faces`` the points are splats (shaded by ``normals`` if given, else by depth); with
    them a shaded mesh (front faces blue-grey, back faces orange, boundary edges red).
    ``loops``: index sequences (e.g. ``[l["indices"] for l in boundary_loops(p)["loops"]]``),
    drawn closed over the scene. ``view``: iso, front, back, top, bottom, left, right.
    """
    p = _points(points)
    f = None if faces is None else _faces(faces)
    n = None if normals is None else _points(normals, "normals")
    ls = None if loops is None else [np.asarray(l, dtype=np.int64).astype(np.uint32).tolist() for l in loops]
    w, h = (int(size[0]), int(size[1]))
    return _native.render(p, f, n, ls, view, w, h, shading, bool(wireframe), point_radius)
