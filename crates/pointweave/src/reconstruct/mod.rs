//! Interpolating triangulations of point clouds: every vertex of the output is an input point.
//!
//! * [`meshless`](mod@meshless): disc-like clouds by meshless parameterization (thesis chapter 6): the outer
//!   boundary loop onto a convex border, every other point a convex combination of its Delaunay
//!   neighbours, one sparse solve, and the 2D Delaunay triangulation of the parameter points
//!   lifted to 3D.
//! * [`holes`](mod@holes): clouds with holes (thesis chapter 7): every hole filled with virtual points at its
//!   rim's spacing for the parameterization, then the hole loops as constraints and the virtual
//!   points removed, so that holes stay open and undistorted.
//! * [`snap`](mod@snap): closed clouds of any genus by volumetric snapping (thesis chapter 8): the
//!   outer surface of the voxelized Delaunay cover, its grid vertices snapped to their nearest
//!   points by link-condition edge collapses, so the result is a closed 2-manifold.
//! * [`flips`]: normal-guided edge flips that repair diagonals folded by a distorted map.
//! * [`planar`]: the 2D (constrained) Delaunay triangulation of parameter points as index
//!   triangles.
//! * `sweep_hull` (private): the fast 2D Delaunay triangulation behind [`planar`], as
//!   half-edges.
//! * `constrained_edges` (private): constraint edges forced into those half-edges by flips.
//! * [`weatherill_hassan`]: virtual points filling a polygon at its boundary's spacing.

mod constrained_edges;
pub mod flips;
pub mod holes;
pub mod meshless;
pub mod planar;
pub mod snap;
mod sweep_hull;
pub mod weatherill_hassan;

pub use holes::{holes, HoleLayout, HoleReport, HolesParams, HolesResult};
pub use meshless::{
    meshless, meshless_system, MeshlessBorder, MeshlessError, MeshlessParams, MeshlessResult, MeshlessSystem,
    MeshlessWeights, Triangulation, MESHLESS_TOLERANCE,
};
pub use planar::{constrained_2d, delaunay_2d, ConstrainedTriangulation, PlanarError, PlanarTriangulation};
pub use snap::{snap, SnapError, SnapParams, SnapResult, VoxelSize};
pub use weatherill_hassan::{fill_polygon, FillError, FillParams, PolygonFill};
