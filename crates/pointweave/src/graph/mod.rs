//! Graphs on point indices (thesis §2.1, §2.4.2, §5): undirected CSR graphs, connected and
//! biconnected components, union–find, minimum spanning forests, the Euclidean minimum spanning
//! tree and Gabriel subgraphs.
//!
//! These are general building blocks: [`CsrGraph`] stores any undirected simple graph (the
//! undirected kNN graph via [`CsrGraph::from_neighbourhoods`], a spanning tree via
//! [`CsrGraph::from_edges`]); the directed, weighted kNN graph `G_k(P)` is
//! [`crate::neighbourhood::Neighbourhoods`] itself (CSR rows of neighbour indices and distances).
//! [`minimum_spanning_forest`] is Kruskal's algorithm with a parallel sort and a deterministic
//! `(weight, i, j)` tie-break; [`euclidean_mst`] builds the EMST from a kNN candidate graph and
//! links what it leaves apart exactly; [`minimum_spanning_graph`] is the MSG of §2.4.2 (Kruskal
//! plus cycle-closing edges of long cycles); [`gabriel_subgraph`] filters any geometric graph by empty
//! diametral balls; [`biconnected_components`] gives blocks and cut vertices without recursion.
//! Normal orientation ([`crate::normals::orient_mst`]) was the first user; boundary loops
//! (thesis chapter 5) use all of them.

pub mod blocks;
pub mod csr;
pub mod emst;
pub mod gabriel;
pub mod msg;
pub mod mst;
pub mod outerplanar;
pub mod shortest_paths;
pub mod union_find;

pub use blocks::{biconnected_components, Blocks};
pub use csr::{connected_components, Components, CsrGraph};
pub use emst::{euclidean_mst, Emst};
pub use gabriel::gabriel_subgraph;
pub use msg::minimum_spanning_graph;
pub use mst::{minimum_spanning_forest, SpanningForest, WeightedEdge};
pub use outerplanar::{
    barycentric_map, hamiltonian_cycle, test_outerplanar, OuterplanarError, OuterplanarTest, Weights,
};
pub use shortest_paths::{double_sweep_path, farthest_vertex};
pub use union_find::UnionFind;

/// Why a graph could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GraphError {
    /// An edge names a vertex that does not exist.
    #[error("edge {edge} has endpoint {vertex}, but the graph has only {vertices} vertices")]
    VertexOutOfRange {
        /// Position of the edge in the input.
        edge: usize,
        /// The offending endpoint.
        vertex: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// An edge weight is NaN or infinite.
    #[error("edge {edge} has non-finite weight {weight}")]
    NonFiniteWeight {
        /// Position of the edge in the input.
        edge: usize,
        /// The weight.
        weight: f64,
    },
    /// More vertices than `u32` indices can address.
    #[error("{vertices} vertices exceed the supported maximum of u32::MAX")]
    TooManyVertices {
        /// Number of vertices requested.
        vertices: usize,
    },
    /// A structure violates its invariants (reported by `validate`).
    #[error("invalid graph: {what}")]
    Invalid {
        /// The first violation found.
        what: String,
    },
}
