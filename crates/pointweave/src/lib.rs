//! # pointweave
//!
//! Point cloud processing with linear algebra and graph theory, after K. Volodine,
//! *Point Cloud Processing Using Linear Algebra and Graph Theory* (K.U.Leuven, 2007).
//!
//! ## Pipeline
//!
//! ```text
//! io ──> types ──> spatial ──> neighbourhood ──> normals ──> (graph, local_delaunay, laplacian,
//!                                                            boundary, param, reconstruct, smooth)
//!                  mesh (topology report, validate) <── every stage that outputs triangles
//! ```
//!
//! 1. [`io`] reads PLY, OBJ, OFF, XYZ, PCD and LAS/LAZ into a [`io::Dataset`] and writes them back
//!    atomically (temporary file, then rename).
//! 2. [`spatial`] builds a [`spatial::KdTree`] (or the thesis's [`spatial::Octree`], or the
//!    [`spatial::BruteForce`] oracle) behind one [`spatial::SpatialIndex`] trait.
//! 3. [`neighbourhood`] turns an index into flat CSR [`neighbourhood::Neighbourhoods`] (kNN, ball,
//!    or ball capped at k) for all points, in parallel and deterministically.
//! 4. [`normals`] estimates PCA normals with local frames and orients them consistently
//!    (minimum-spanning-tree propagation, or towards a viewpoint).
//! 5. [`mesh`] reports the topology of any triangle mesh (manifoldness, boundary loops, Euler
//!    characteristic, genus).
//! 6. [`surface`] bundles the oriented sample (neighbourhoods, normals, frames, Delaunay stars)
//!    that [`boundary`] (ordered boundary loops, chapter 5) and [`reconstruct`] (interpolating
//!    triangulations: meshless parameterization and clouds with holes, chapters 6–7) share.
//! 7. [`smooth`] smooths anything defined on a graph (clouds, meshes, curve networks, signals) by
//!    Tikhonov regularization of the generalized Laplacian, with λ chosen from a deviation budget
//!    (a noise level, given or estimated; an SSE; a maximum deviation per point; chapter 9).
//! 8. [`render`] draws clouds, meshes and curves into PNG images (headless, deterministic).
//!
//! ## Conventions
//!
//! * `f64` coordinates throughout ([`types::Point3`] is `glam::DVec3`); stored topology uses `u32`
//!   indices; neighbourhoods and graphs are flat CSR arrays.
//! * Every stage takes plain data and a `XxxParams` struct with documented, scale-relative
//!   defaults and returns a named result struct. Lengths are relative to the measured average
//!   spacing unless the name says otherwise; "automatic" is `None`.
//! * Every stage has its own small error enum whose variants name the offending point or index.
//! * Results are deterministic: the same input gives the same output for any thread count.
#![deny(missing_docs)]

pub mod boundary;
pub mod graph;
pub mod io;
pub mod laplacian;
pub mod linalg;
pub mod local_delaunay;
pub mod mesh;
pub mod neighbourhood;
pub mod normals;
pub mod param;
pub mod progress;
pub mod reconstruct;
pub mod render;
pub mod smooth;
pub mod spatial;
pub mod surface;
pub mod types;

pub use types::{Aabb, Point3, PointCloud, Polyline, TriMesh, Vector3};
