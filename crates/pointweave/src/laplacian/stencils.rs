//! Stencils: for every point, its neighbours, as a ring in cyclic order (mesh 1-rings, Delaunay
//! neighbourhoods) or as an unordered set (kNN, graphs, polylines, curve networks, path graphs).
//!
//! Curves (ALGORITHMS.md §9.2): a polyline vertex's stencil is its predecessor and successor, so
//! reciprocal weights give the chord-ratio weights `w_{i,i−1} = h₊/(h₋ + h₊)`,
//! `w_{i,i+1} = h₋/(h₋ + h₊)` after row normalization (the point dividing the chord
//! `p_{i−1} p_{i+1}` in the ratio `h₋ : h₊`). A curve network's junction has every incident
//! polyline's neighbour in its stencil (fixing junctions instead is the solver's choice: fixed
//! points). A path graph `0 − 1 − … − n−1` with uniform weights gives second differences, the
//! Whittaker–Henderson smoother of histograms and signals.

use super::LaplacianError;
use crate::graph::CsrGraph;
use crate::local_delaunay::DelaunayNeighbourhoods;
use crate::mesh::MeshTopology;
use crate::neighbourhood::Neighbourhoods;
use crate::types::{Polyline, TriMesh};

/// The neighbours of every point in CSR form, with whether they form a ring (see
/// [`super::weights`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stencils {
    /// `len() + 1` offsets into `indices`.
    pub offsets: Vec<usize>,
    /// Neighbours, point after point; in cyclic order when `ordered`.
    pub indices: Vec<u32>,
    /// Whether each ring closes (`p_{m−1}` and `p_0` consecutive); all `false` when not `ordered`.
    pub closed: Vec<bool>,
    /// Whether the neighbours are rings in cyclic order (required by the cotangent, mean value
    /// and shape-preserving weights).
    pub ordered: bool,
}

impl Stencils {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.closed.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.closed.is_empty()
    }

    /// The neighbours of point `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Unordered stencils from neighbourhoods (e.g. the k nearest neighbours).
    pub fn from_neighbourhoods(nb: &Neighbourhoods) -> Self {
        Stencils {
            offsets: nb.offsets.clone(),
            indices: nb.indices.clone(),
            closed: vec![false; nb.len()],
            ordered: false,
        }
    }

    /// Unordered stencils from an undirected graph: every vertex's neighbours in the graph (a
    /// curve network, the symmetrized kNN graph, any graph).
    pub fn from_graph(graph: &CsrGraph) -> Self {
        Stencils {
            offsets: graph.offsets.clone(),
            indices: graph.targets.clone(),
            closed: vec![false; graph.len()],
            ordered: false,
        }
    }

    /// The stencils of polylines (a curve or a curve network) on `points` vertices: every vertex
    /// has its neighbours along every polyline through it (closed polylines wrap around);
    /// vertices on no polyline get empty stencils.
    ///
    /// # Errors
    /// [`LaplacianError::NeighbourOutOfRange`] for a polyline index `≥ points`.
    pub fn from_polylines(points: usize, polylines: &[Polyline]) -> Result<Self, LaplacianError> {
        let mut edges = Vec::new();
        for line in polylines {
            let v = &line.indices;
            if let Some(&bad) = v.iter().find(|&&i| i as usize >= points) {
                return Err(LaplacianError::NeighbourOutOfRange { point: v[0] as usize, neighbour: bad, points });
            }
            edges.extend(v.windows(2).map(|w| [w[0], w[1]]));
            if line.closed && v.len() > 2 {
                edges.push([v[v.len() - 1], v[0]]);
            }
        }
        let graph = CsrGraph::from_edges(points, &edges).expect("indices were checked");
        Ok(Self::from_graph(&graph))
    }

    /// The path graph `0 − 1 − … − n−1`: the stencil of a 1D signal or histogram.
    pub fn path(n: usize) -> Self {
        let line = Polyline { indices: (0..n as u32).collect(), closed: false };
        Self::from_polylines(n, &[line]).expect("indices are in range")
    }

    /// Rings from Delaunay neighbourhoods (closed unless the fan is open; a collinear fan gives an
    /// open ring without triangles).
    pub fn from_delaunay(d: &DelaunayNeighbourhoods) -> Self {
        Stencils {
            offsets: d.offsets.clone(),
            indices: d.indices.clone(),
            closed: d.open.iter().map(|&o| !o).collect(),
            ordered: true,
        }
    }

    /// The 1-rings of a triangle mesh, counter-clockwise as seen with the triangles' orientation:
    /// closed around interior vertices, open (starting at the boundary edge whose triangle lies
    /// counter-clockwise of it) around boundary vertices; empty for unreferenced vertices.
    ///
    /// # Errors
    /// [`LaplacianError::Mesh`] for a mesh that does not validate;
    /// [`LaplacianError::InconsistentOrientation`] when neighbouring triangles disagree in
    /// orientation (no ring order exists then);
    /// [`LaplacianError::NonManifoldVertex`] for a vertex whose faces do not form one fan
    /// (several fans, a non-manifold edge, or inconsistently oriented triangles around it).
    pub fn mesh_one_rings(mesh: &TriMesh) -> Result<Self, LaplacianError> {
        let topology = MeshTopology::new(mesh).map_err(LaplacianError::Mesh)?;
        let inconsistent = (0..topology.num_edges())
            .filter(|&e| matches!(topology.edge_uses(e), [a, b] if a.forward == b.forward))
            .count();
        if inconsistent > 0 {
            return Err(LaplacianError::InconsistentOrientation { edges: inconsistent });
        }
        let n = mesh.vertices.len();
        let mut out = Stencils { offsets: vec![0], ordered: true, ..Default::default() };
        // (from, to): the triangle (v, from, to) is counter-clockwise around v.
        let mut steps: Vec<(u32, u32)> = Vec::new();
        for v in 0..n {
            steps.clear();
            for &f in topology.vertex_faces(v) {
                let t = mesh.triangles[f as usize];
                let k = t.iter().position(|&x| x as usize == v).expect("the face contains its vertex");
                let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                if a as usize == v || b as usize == v || a == b {
                    return Err(LaplacianError::NonManifoldVertex { vertex: v });
                }
                steps.push((a, b));
            }
            steps.sort_unstable();
            if steps.windows(2).any(|w| w[0].0 == w[1].0) {
                return Err(LaplacianError::NonManifoldVertex { vertex: v });
            }
            let next = |a: u32| steps.binary_search_by_key(&a, |s| s.0).ok().map(|p| steps[p].1);
            // Start where no step arrives (boundary), else at the smallest neighbour.
            let mut arrivals: Vec<u32> = steps.iter().map(|s| s.1).collect();
            arrivals.sort_unstable();
            if arrivals.windows(2).any(|w| w[0] == w[1]) {
                return Err(LaplacianError::NonManifoldVertex { vertex: v });
            }
            let starts: Vec<u32> = steps.iter().map(|s| s.0).filter(|a| arrivals.binary_search(a).is_err()).collect();
            let closed = starts.is_empty();
            if starts.len() > 1 {
                return Err(LaplacianError::NonManifoldVertex { vertex: v });
            }
            let before = out.indices.len();
            if let Some(&first) = starts.first().or(steps.first().map(|s| &s.0)) {
                let mut a = first;
                loop {
                    out.indices.push(a);
                    match next(a) {
                        Some(b) if b != first => a = b,
                        Some(_) => break,
                        None => break,
                    }
                    if out.indices.len() - before > steps.len() + 1 {
                        return Err(LaplacianError::NonManifoldVertex { vertex: v });
                    }
                }
            }
            // Every face used once: one fan, not several.
            let ring_len = out.indices.len() - before;
            let triangles = if closed { ring_len } else { ring_len.saturating_sub(1) };
            if triangles != steps.len() {
                return Err(LaplacianError::NonManifoldVertex { vertex: v });
            }
            out.closed.push(closed && ring_len > 0);
            out.offsets.push(out.indices.len());
        }
        Ok(out)
    }

    /// Checks the lengths and that every neighbour index is `< points`.
    pub(crate) fn check(&self, points: usize) -> Result<(), LaplacianError> {
        if self.len() != points || self.offsets.len() != points + 1 {
            return Err(LaplacianError::LengthMismatch { points, stencils: self.len() });
        }
        for i in 0..points {
            if let Some(&j) = self.of(i).iter().find(|&&j| j as usize >= points) {
                return Err(LaplacianError::NeighbourOutOfRange { point: i, neighbour: j, points });
            }
        }
        Ok(())
    }
}
