//! The native part of the `pointweave` Python package (PyO3 + numpy, abi3): thin wrappers over
//! the library's stages. The Python layer (`python/pointweave/__init__.py`) converts inputs to
//! C-contiguous float64 `(n, 3)` arrays (no copy when they already are), so these functions
//! borrow numpy's memory directly as `&[Point3]`; every stage runs with the GIL released; a Rust
//! error becomes `pointweave.PointweaveError` (a `ValueError`) with the library's message, the
//! one the CLI prints after the file name.

use std::path::Path;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use pointweave::boundary::{boundary_loops as find_loops, BoundaryParams};
use pointweave::io::{Dataset, WriteOptions};
use pointweave::laplacian::WeightKind;
use pointweave::mesh::{topology_report_welded, WeldRule};
use pointweave::neighbourhood::Neighbourhood;
use pointweave::normals::{estimate_normals, NormalParams, Orientation};
use pointweave::param::{map_disc_mesh, BorderShape, ConvexMapParams, DiscMapParams, Spacing};
use pointweave::progress::NoProgress;
use pointweave::reconstruct::{
    holes, meshless, snap, HolesParams, MeshlessError, MeshlessParams, MeshlessWeights, SnapParams, VoxelSize,
};
use pointweave::smooth::kinds::{columns, points_of};
use pointweave::smooth::{
    cloud_laplacian, feature_laplacian, mesh_laplacian, minimal_surface as minimal_surface_of, smooth as smooth_graph,
    Budget, CloudStencil, DeviationNorm, FeatureParams, MinimalSurfaceParams, MESH_WEIGHTS,
};
use pointweave::{Point3, PointCloud, TriMesh, Vector3};

create_exception!(_native, PointweaveError, PyValueError, "An input pointweave cannot use, with the reason.");

fn fail(e: impl std::fmt::Display) -> PyErr {
    PointweaveError::new_err(e.to_string())
}

/// `(n, 3)` float64 C-contiguous array as points (no copy).
fn as_points<'a>(a: &'a PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<&'a [Point3]> {
    let shape = a.shape();
    if shape[1] != 3 {
        return Err(fail(format!("{what} must be an (n, 3) array, got shape ({}, {})", shape[0], shape[1])));
    }
    let flat = a.as_slice().map_err(|_| fail(format!("{what} must be C-contiguous")))?;
    Ok(bytemuck::cast_slice(flat))
}

/// `(m, 3)` uint32 faces, every index checked against `n`.
fn as_faces(a: &PyReadonlyArray2<'_, u32>, n: usize) -> PyResult<Vec<[u32; 3]>> {
    let shape = a.shape();
    if shape[1] != 3 {
        return Err(fail(format!("faces must be an (m, 3) array, got shape ({}, {})", shape[0], shape[1])));
    }
    let flat = a.as_slice().map_err(|_| fail("faces must be C-contiguous"))?;
    let faces: Vec<[u32; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    if let Some((f, i)) =
        faces.iter().enumerate().find_map(|(f, t)| t.iter().find(|&&i| i as usize >= n).map(|&i| (f, i)))
    {
        return Err(fail(format!("face {f} refers to vertex {i}, but there are {n} vertices")));
    }
    Ok(faces)
}

fn points_array<'py>(py: Python<'py>, p: &[Point3]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = p.iter().flat_map(|v| v.to_array()).collect();
    Array2::from_shape_vec((p.len(), 3), flat).expect("n × 3").into_pyarray(py)
}

fn faces_array<'py>(py: Python<'py>, t: &[[u32; 3]]) -> Bound<'py, PyArray2<u32>> {
    let flat: Vec<u32> = t.iter().flatten().copied().collect();
    Array2::from_shape_vec((t.len(), 3), flat).expect("m × 3").into_pyarray(py)
}

/// A `serde_json::Value` as a Python object (through the `json` module).
fn to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (v.to_string(),))
}

/// Reads a point cloud or mesh; see the Python docstring.
#[pyfunction]
fn read<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let d = py.allow_threads(|| pointweave::io::read(Path::new(path))).map_err(fail)?;
    let out = PyDict::new(py);
    out.set_item("points", points_array(py, &d.cloud.positions))?;
    out.set_item("normals", d.cloud.normals.as_ref().map(|n| points_array(py, n)))?;
    let colors = d.cloud.colors.as_ref().map(|c| {
        let flat: Vec<u8> = c.iter().flatten().copied().collect();
        Array2::from_shape_vec((c.len(), 3), flat).expect("n × 3").into_pyarray(py)
    });
    out.set_item("colors", colors)?;
    out.set_item("faces", (!d.triangles.is_empty()).then(|| faces_array(py, &d.triangles)))?;
    let edges = (!d.edges.is_empty()).then(|| {
        let flat: Vec<u32> = d.edges.iter().flatten().copied().collect();
        Array2::from_shape_vec((d.edges.len(), 2), flat).expect("e × 2").into_pyarray(py)
    });
    out.set_item("edges", edges)?;
    let lines = PyList::empty(py);
    for l in &d.polylines {
        let item = PyDict::new(py);
        item.set_item("indices", PyArray1::from_slice(py, &l.indices))?;
        item.set_item("closed", l.closed)?;
        lines.append(item)?;
    }
    out.set_item("polylines", lines)?;
    Ok(out)
}

/// Writes points (with optional normals, colours and faces); see the Python docstring.
#[pyfunction]
#[pyo3(signature = (path, points, normals=None, colors=None, faces=None, ascii=false))]
fn write(
    py: Python<'_>,
    path: &str,
    points: PyReadonlyArray2<'_, f64>,
    normals: Option<PyReadonlyArray2<'_, f64>>,
    colors: Option<PyReadonlyArray2<'_, u8>>,
    faces: Option<PyReadonlyArray2<'_, u32>>,
    ascii: bool,
) -> PyResult<()> {
    let p = as_points(&points, "points")?;
    let mut cloud = PointCloud::from_positions(p.to_vec());
    if let Some(n) = &normals {
        let n: &[Vector3] = as_points(n, "normals")?;
        cloud.normals = Some(n.to_vec());
    }
    if let Some(c) = &colors {
        let flat = c.as_slice().map_err(|_| fail("colors must be C-contiguous"))?;
        if c.shape()[1] != 3 {
            return Err(fail("colors must be an (n, 3) uint8 array"));
        }
        cloud.colors = Some(flat.chunks_exact(3).map(|x| [x[0], x[1], x[2]]).collect());
    }
    let mut data = Dataset::from_cloud(cloud);
    if let Some(f) = &faces {
        data.triangles = as_faces(f, p.len())?;
    }
    data.validate().map_err(fail)?;
    py.allow_threads(|| pointweave::io::write(Path::new(path), &data, &WriteOptions { ascii })).map_err(fail)
}

/// PCA normals, oriented; see the Python docstring.
#[pyfunction]
#[pyo3(signature = (points, k=16, orient="mst", viewpoint=None))]
fn normals<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    k: usize,
    orient: &str,
    viewpoint: Option<[f64; 3]>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = as_points(&points, "points")?;
    let orientation = match (orient, viewpoint) {
        ("mst", None) => Orientation::Mst { k: None, primary_k: None },
        ("viewpoint", Some(v)) => Orientation::Viewpoint(Point3::from_array(v)),
        ("viewpoint", None) => return Err(fail("orient=\"viewpoint\" needs viewpoint=(x, y, z)")),
        ("none", None) => Orientation::None,
        ("mst" | "none", Some(_)) => return Err(fail("viewpoint only applies to orient=\"viewpoint\"")),
        (o, _) => return Err(fail(format!("orient must be \"mst\", \"viewpoint\" or \"none\", got {o:?}"))),
    };
    let params = NormalParams { neighbourhood: Neighbourhood::Knn { k }, orientation, ..NormalParams::default() };
    let r = py.allow_threads(|| estimate_normals(p, &params, &NoProgress)).map_err(fail)?;
    Ok(points_array(py, r.normals()))
}

/// The topology report of a triangle mesh (the `check` keys); see the Python docstring.
#[pyfunction]
#[pyo3(signature = (vertices, faces, weld="exact"))]
fn check<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
    weld: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let v = as_points(&vertices, "vertices")?;
    let mesh = TriMesh { vertices: v.to_vec(), triangles: as_faces(&faces, v.len())? };
    let report = py
        .allow_threads(|| match weld {
            "exact" => Ok(topology_report_welded(&mesh, WeldRule::Exact)),
            "f32" => Ok(topology_report_welded(&mesh, WeldRule::F32)),
            "none" => Ok(pointweave::mesh::topology_report(&mesh)),
            other => Err(format!("weld must be \"exact\", \"f32\" or \"none\", got {other:?}")),
        })
        .map_err(fail)?
        .map_err(fail)?;
    to_py(py, &serde_json::to_value(report).map_err(fail)?)
}

/// Boundary loops of a point cloud; see the Python docstring.
#[pyfunction]
#[pyo3(signature = (points, normals=None, k=None))]
fn boundary_loops<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    normals: Option<PyReadonlyArray2<'py, f64>>,
    k: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = as_points(&points, "points")?;
    let n = match &normals {
        Some(n) => Some(as_points(n, "normals")?),
        None => None,
    };
    let params = BoundaryParams { k, ..BoundaryParams::default() };
    let r = py.allow_threads(|| find_loops(p, n, &params, &NoProgress)).map_err(fail)?;
    let loops = PyList::empty(py);
    for l in &r.loops {
        let item = PyDict::new(py);
        item.set_item("indices", PyArray1::from_slice(py, &l.indices))?;
        item.set_item("closed", l.closed)?;
        item.set_item("kind", to_py(py, &serde_json::to_value(l.kind).map_err(fail)?)?)?;
        item.set_item("length", l.length)?;
        item.set_item("confidence", l.confidence)?;
        loops.append(item)?;
    }
    let out = PyDict::new(py);
    out.set_item("loops", loops)?;
    out.set_item("boundary_points", PyArray1::from_slice(py, &r.boundary_points))?;
    out.set_item("k", r.k)?;
    out.set_item("guaranteed_hole_radius", r.guaranteed_hole_radius)?;
    Ok(out)
}

/// What one meshing method returned.
enum Meshed {
    Parameterized { method: &'static str, tri: Box<pointweave::reconstruct::Triangulation> },
    Snapped(Box<pointweave::reconstruct::SnapResult>),
}

/// Interpolating triangulation; see the Python docstring.
#[pyfunction]
#[pyo3(signature = (points, normals=None, method="auto", k=16, weights="mean-value", voxel_size=None, resolution=None))]
#[allow(clippy::too_many_arguments)]
fn mesh<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    normals: Option<PyReadonlyArray2<'py, f64>>,
    method: &str,
    k: usize,
    weights: &str,
    voxel_size: Option<f64>,
    resolution: Option<f64>,
) -> PyResult<(Bound<'py, PyArray2<u32>>, Bound<'py, PyAny>)> {
    let p = as_points(&points, "points")?;
    let n = match &normals {
        Some(n) => Some(as_points(n, "normals")?),
        None => None,
    };
    let weights = match weights {
        "mean-value" => MeshlessWeights::MeanValue,
        "shape-preserving" => MeshlessWeights::ShapePreserving,
        "uniform" => MeshlessWeights::Uniform,
        "reciprocal" => MeshlessWeights::Reciprocal,
        w => {
            return Err(fail(format!("weights must be mean-value, shape-preserving, uniform or reciprocal, got {w:?}")))
        }
    };
    if !matches!(method, "auto" | "meshless" | "holes" | "snap") {
        return Err(fail(format!("method must be auto, meshless, holes or snap, got {method:?}")));
    }
    let params = MeshlessParams { k, weights, ..MeshlessParams::default() };
    let mut snap_params = SnapParams::default();
    if let Some(h) = voxel_size {
        snap_params.voxel = VoxelSize::Absolute(h);
    }
    if let Some(r) = resolution {
        snap_params.voxel = VoxelSize::Spacings(r);
    }
    let outcome = py.allow_threads(|| -> Result<Meshed, String> {
        let run_snap = || snap(p, n, &snap_params, &NoProgress).map(|r| Meshed::Snapped(Box::new(r)));
        match method {
            "meshless" => meshless(p, n, &params, &NoProgress)
                .map(|r| Meshed::Parameterized { method: "meshless", tri: Box::new(r.triangulation) })
                .map_err(|e| e.to_string()),
            "snap" => run_snap().map_err(|e| e.to_string()),
            _ => match holes(p, n, &HolesParams { meshless: params, ..HolesParams::default() }, &NoProgress) {
                Ok(r) => {
                    let method = if method == "auto" && r.hole_loops.is_empty() { "meshless" } else { "holes" };
                    Ok(Meshed::Parameterized { method, tri: Box::new(r.triangulation) })
                }
                Err(MeshlessError::NoBoundary { .. }) if method == "auto" => run_snap().map_err(|e| e.to_string()),
                Err(e) => Err(e.to_string()),
            },
        }
    });
    let outcome = outcome.map_err(fail)?;
    let stages = |s: &[(&'static str, f64)]| {
        s.iter().map(|(k, v)| ((*k).to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>()
    };
    let (faces, report) = match &outcome {
        Meshed::Parameterized { method, tri } => (
            &tri.mesh.triangles,
            serde_json::json!({
                "method": method,
                "points": p.len(),
                "points_used": tri.topology.referenced_vertices,
                "points_dropped": tri.dropped.len(),
                "dropped": tri.dropped,
                "flipped_against_normals": tri.flipped_against_normals,
                "solver": tri.solve,
                "topology": tri.topology,
                "stages": stages(&tri.stage_seconds),
            }),
        ),
        Meshed::Snapped(r) => (
            &r.mesh.triangles,
            serde_json::json!({
                "method": "snap",
                "points": p.len(),
                "points_used": r.points_used,
                "points_unused": p.len() - r.points_used,
                "spacing": r.spacing,
                "voxel_size": r.voxel_size,
                "folds": r.folds,
                "leak_retries": r.leak_retries,
                "fan_neighbours": r.fan_neighbours,
                "sampling_regularity": r.sampling_regularity,
                "tracer_bytes": r.tracer_bytes,
                "topology": r.topology,
                "stages": stages(&r.stage_seconds),
            }),
        ),
    };
    Ok((faces_array(py, faces), to_py(py, &report)?))
}

/// Smoothing within a deviation budget; see the Python docstring.
#[pyfunction]
#[pyo3(signature = (points, faces=None, sigma=None, sse=None, lam=None, max_deviation=None, laplacian="isotropic", k=None, fixed_boundary=false, fixed=None, data_weights=None, minimal_surface=false))]
#[allow(clippy::too_many_arguments)]
fn smooth<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    faces: Option<PyReadonlyArray2<'py, u32>>,
    sigma: Option<f64>,
    sse: Option<f64>,
    lam: Option<f64>,
    max_deviation: Option<f64>,
    laplacian: &str,
    k: Option<usize>,
    fixed_boundary: bool,
    fixed: Option<PyReadonlyArray1<'py, u32>>,
    data_weights: Option<PyReadonlyArray1<'py, f64>>,
    minimal_surface: bool,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyAny>)> {
    let p = as_points(&points, "points")?;
    let faces = match &faces {
        Some(f) => Some(as_faces(f, p.len())?),
        None => None,
    };
    let fixed: Vec<u32> = match &fixed {
        Some(f) => f.as_slice().map_err(|_| fail("fixed must be C-contiguous"))?.to_vec(),
        None => Vec::new(),
    };
    let data_weights: Option<Vec<f64>> = match &data_weights {
        Some(w) => Some(w.as_slice().map_err(|_| fail("data_weights must be C-contiguous"))?.to_vec()),
        None => None,
    };
    if minimal_surface {
        let Some(f) = faces else { return Err(fail("minimal_surface applies to meshes (give faces)")) };
        if sigma.is_some() || sse.is_some() || lam.is_some() || max_deviation.is_some() {
            return Err(fail("minimal_surface takes no budget: it is the λ = ∞ limit with the boundary fixed"));
        }
        if !fixed.is_empty() || data_weights.is_some() || laplacian != "isotropic" || k.is_some() {
            return Err(fail("minimal_surface takes no fixed, data_weights, laplacian or k"));
        }
        let mesh = TriMesh { vertices: p.to_vec(), triangles: f };
        let r = py
            .allow_threads(|| minimal_surface_of(&mesh, &MinimalSurfaceParams::default(), &NoProgress))
            .map_err(fail)?;
        let report = serde_json::json!({
            "kind": "mesh",
            "mode": "minimal-surface",
            "points": p.len(),
            "iterations": r.iterations,
            "converged": r.converged,
            "stop": r.stop,
            "last_move": r.last_move,
            "area_before": r.areas[0],
            "area_after": r.areas.last(),
        });
        return Ok((points_array(py, &r.positions), to_py(py, &report)?));
    }
    let budget = match (sigma, sse, lam, max_deviation) {
        (None, None, None, None) => Budget::SigmaAuto,
        (Some(s), None, None, None) => Budget::Sigma(s),
        (None, Some(s), None, None) => Budget::Sse(s),
        (None, None, Some(l), None) => Budget::Lambda(l),
        (None, None, None, Some(e)) => Budget::MaxDeviation { epsilon: e, norm: DeviationNorm::Euclidean },
        _ => return Err(fail("give at most one of sigma, sse, lam and max_deviation")),
    };
    let feature = match laplacian {
        "isotropic" => false,
        "feature" => true,
        l => return Err(fail(format!("laplacian must be \"isotropic\" or \"feature\", got {l:?}"))),
    };
    if fixed_boundary && faces.is_none() {
        return Err(fail("fixed_boundary applies to meshes (give faces)"));
    }
    let run = || -> Result<(Vec<Point3>, serde_json::Value), String> {
        let mut graph = match &faces {
            Some(f) => {
                let m = TriMesh { vertices: p.to_vec(), triangles: f.clone() };
                mesh_laplacian(&m, MESH_WEIGHTS, fixed_boundary)
            }
            None => {
                let stencil = k.map_or(CloudStencil::KNN, |k| CloudStencil::KNN.with_k(k));
                cloud_laplacian(p, stencil, stencil.default_weights())
            }
        }
        .map_err(|e| e.to_string())?;
        graph.hold_input_points(&fixed, p.len()).map_err(|e| e.to_string())?;
        if let Some(w) = &data_weights {
            graph.weigh_input_points(w, p.len()).map_err(|e| e.to_string())?;
        }
        let data = graph.restrict(&columns(p));
        if feature {
            let lf = feature_laplacian(&graph.laplacian, &data, graph.shape_dim, &FeatureParams::default())
                .map_err(|e| e.to_string())?;
            graph.laplacian = lf.matrix;
        }
        let params = graph.smooth_params(budget);
        let r = smooth_graph(&graph.laplacian, &data, &params).map_err(|e| e.to_string())?;
        let x = graph.expand(r.x.clone());
        let report = serde_json::json!({
            "kind": if faces.is_some() { "mesh" } else { "cloud" },
            "points": p.len(),
            "fixed_points": graph.held_input_points(p.len()),
            "data_weights": data_weights.is_some(),
            "lambda": if r.lambda.is_finite() { serde_json::json!(r.lambda) } else { serde_json::json!("inf") },
            "sigma": r.noise.as_ref().map(|e| e.sigma).or(sigma),
            "sse": r.sse,
            "target_sse": r.target_sse,
            "target_met": r.met,
            "max_deviation": r.max_deviation,
            "roughness_before": r.roughness_before,
            "roughness_after": r.roughness_after,
            "solves": r.solves,
            "solver": r.method,
            "stages": r.seconds,
            "search": {"model": r.model, "solves": r.evaluations},
        });
        Ok((points_of(&x), report))
    };
    let (smoothed, report) = py.allow_threads(run).map_err(fail)?;
    Ok((points_array(py, &smoothed), to_py(py, &report)?))
}

/// Parameterization of a disc mesh; see the Python docstring.
#[pyfunction]
#[pyo3(signature = (vertices, faces, weights="mean-value", border="circle", spacing="chord"))]
fn parameterize<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
    weights: &str,
    border: &str,
    spacing: &str,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyAny>)> {
    let v = as_points(&vertices, "vertices")?;
    let mesh = TriMesh { vertices: v.to_vec(), triangles: as_faces(&faces, v.len())? };
    let weights = match weights {
        "tutte" | "uniform" => WeightKind::Uniform,
        "reciprocal" => WeightKind::Reciprocal,
        "cotangent" => WeightKind::Cotangent,
        "mean-value" => WeightKind::MeanValue,
        "shape-preserving" => WeightKind::ShapePreserving,
        w => {
            return Err(fail(format!(
                "weights must be tutte, reciprocal, cotangent, mean-value or shape-preserving, got {w:?}"
            )))
        }
    };
    let border = match border {
        "circle" => BorderShape::Circle,
        "square" => BorderShape::Square,
        b => return Err(fail(format!("border must be \"circle\" or \"square\", got {b:?}"))),
    };
    let spacing = match spacing {
        "uniform" => Spacing::Uniform,
        "chord" => Spacing::ChordLength,
        "centripetal" => Spacing::Centripetal,
        s => return Err(fail(format!("spacing must be uniform, chord or centripetal, got {s:?}"))),
    };
    let params = DiscMapParams { border, spacing, map: ConvexMapParams { weights, ..ConvexMapParams::default() } };
    let d = py.allow_threads(|| map_disc_mesh(&mesh, &params)).map_err(fail)?;
    let flat: Vec<f64> = d.map.uv.iter().flatten().copied().collect();
    let uv = Array2::from_shape_vec((d.map.uv.len(), 2), flat).expect("n × 2").into_pyarray(py);
    let report = serde_json::json!({
        "boundary_vertices": d.boundary.len(),
        "flipped_triangles": d.flipped_triangles,
        "reoriented_faces": d.reoriented_faces,
        "solver": d.map.solve,
        "distortion": d.distortion,
    });
    Ok((uv, to_py(py, &report)?))
}

/// A headless render as an `(height, width, 3)` uint8 array; see the Python docstring.
#[pyfunction]
#[pyo3(signature = (points, faces=None, normals=None, loops=None, view="iso", width=1024, height=768, shading="flat", wireframe=false, point_radius=None))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    faces: Option<PyReadonlyArray2<'py, u32>>,
    normals: Option<PyReadonlyArray2<'py, f64>>,
    loops: Option<Vec<Vec<u32>>>,
    view: &str,
    width: u32,
    height: u32,
    shading: &str,
    wireframe: bool,
    point_radius: Option<f64>,
) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
    use pointweave::render::{Overlay, RenderParams, Shading, View};
    let p = as_points(&points, "points")?;
    let mut data = Dataset::from_cloud(PointCloud::from_positions(p.to_vec()));
    if let Some(f) = &faces {
        data.triangles = as_faces(f, p.len())?;
    }
    if let Some(n) = &normals {
        data.cloud.normals = Some(as_points(n, "normals")?.to_vec());
    }
    let view =
        View::from_name(view).ok_or_else(|| fail(format!("view must be one of {}, got {view:?}", View::names())))?;
    let shading = match shading {
        "flat" => Shading::Flat,
        "smooth" => Shading::Smooth,
        s => return Err(fail(format!("shading must be \"flat\" or \"smooth\", got {s:?}"))),
    };
    let overlay = loops.map(|l| Overlay {
        points: p.to_vec(),
        polylines: l.into_iter().map(|indices| pointweave::Polyline { indices, closed: true }).collect(),
        edges: Vec::new(),
    });
    let params = RenderParams { view, width, height, shading, wireframe, point_radius, ..RenderParams::default() };
    let (image, _) = py.allow_threads(|| pointweave::render::render(&data, overlay.as_ref(), &params)).map_err(fail)?;
    let shape = (image.height as usize, image.width as usize, 3);
    Ok(numpy::ndarray::Array3::from_shape_vec(shape, image.rgb).expect("h × w × 3").into_pyarray(py))
}

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("PointweaveError", m.py().get_type::<PointweaveError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(write, m)?)?;
    m.add_function(wrap_pyfunction!(normals, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(boundary_loops, m)?)?;
    m.add_function(wrap_pyfunction!(mesh, m)?)?;
    m.add_function(wrap_pyfunction!(smooth, m)?)?;
    m.add_function(wrap_pyfunction!(parameterize, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    Ok(())
}
