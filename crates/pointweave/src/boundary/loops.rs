//! From boundary points to ordered loops (thesis §5.2–§5.7; ALGORITHMS.md §5.2–§5.7).
//!
//! Steps, all on the boundary points `B` (numbered `0..|B|` here):
//! 1. **`G_k(B)`**: the symmetrized `k_B`-nearest-neighbour graph among the boundary points only
//!    (default `k_B = 6`).
//! 2. **Gabriel subgraph** with `B` as blockers: on a chain of boundary points the point in the
//!    middle blocks the long edges, leaving mostly consecutive pairs.
//! 3. **Inner-edge removal** (the separating plane of Fig. 5.4): for an edge `ab` with mean
//!    normal `n` and direction `t`, the plane through the midpoint `m` with normal `ν = t × n`
//!    contains the edge and the surface normal. If the non-boundary points within `|ab|` of `m`
//!    and beside the edge (their projection on the edge's line falls inside it) lie on both sides
//!    of it, farther than [`LoopParams::inner_margin`] `|ab|`, the surface surrounds the edge: it runs through the interior
//!    (across a thick band or a narrow part) and is removed.
//! 4. Per connected component: **spurs** (degree-1 vertices) are removed repeatedly; then the
//!    **optimization step** of §5.7 in one greedy pass: edges are visited from the longest down
//!    and an edge is deleted when both its endpoints keep degree at least 2 (it is not
//!    *essential*: every Hamiltonian circuit uses the edges of degree-2 vertices). This thins
//!    bands two points thick to a zigzag and removes the chords of small triangles.
//! 5. **Biconnect and circuit**: the blocks of the component; when its largest block holds most of
//!    it, the **Hamiltonian circuit** of that block by the 1D barycentric map (Algorithm 1,
//!    `graph::hamiltonian_cycle`) is the loop; the other vertices (band points hanging off it)
//!    are left out. Otherwise the component is a chain of blocks (a loop broken somewhere): it is
//!    ordered by the 1D barycentric map between the two ends of a longest shortest path
//!    (Algorithm 4, BARYCENTRIC BICONNECT) and closed when its ends are within
//!    [`LoopParams::close_factor`] median edges of each other, else returned as an **open**
//!    chain. A block that is not outerplanar after step 4 is ordered by the map of Algorithm 1
//!    and walked along its edges in that order (the vertices of a parallel path are skipped);
//!    the loop is flagged.
//! 6. **Smoothing** (§5.7): a loop vertex `v` between `u` and `w` is dropped when `uw` is an edge
//!    of the graph and `v` is within `0.1 |uw|` of it (zigzags through two-point-thick bands).
//! 7. **Band thinning** (ours): a vertex `v` that lies more than `0.13 |uw|` beyond the segment of
//!    its loop neighbours towards the surface (towards the centroid of its non-boundary
//!    neighbours) belongs to the inner row of a band and is dropped, pass after pass.
//! 8. **Cutting jumps** (ours, after the exposure filter of `boundary::detect`): an open chain is
//!    cut where a step is longer than [`LoopParams::close_factor`] times its median step (two
//!    pieces of detected points that share a graph component, joined across the surface);
//!    pieces below [`LoopParams::min_points`] are left out and counted.
//!
//! Components with fewer than [`LoopParams::min_points`] points are left out as noise (reported
//! as a count, never silently).

use rayon::prelude::*;

use crate::graph::{
    biconnected_components, connected_components, farthest_vertex, gabriel_subgraph, hamiltonian_cycle, CsrGraph,
    Weights,
};
use crate::laplacian::{Stencils, WeightKind};
use crate::linalg::median;
use crate::neighbourhood::{compute, Neighbourhood, Neighbourhoods};
use crate::param::{convex_combination_map, ConvexMapParams};
use crate::progress::NoProgress;
use crate::spatial::{KdTree, Neighbour, SpatialIndex};
use crate::types::{Point3, Vector3};

/// Options of the loop extraction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopParams {
    /// Neighbours per boundary point in `G_k(B)`. Default 6 (§5.3: 4–8).
    pub k: usize,
    /// Ends of a chain closer than this many median edge lengths are joined. Default 5.
    pub close_factor: f64,
    /// Side margin of the separating-plane test, relative to the edge length. Default 0.25 (the
    /// 0.1 of ALGORITHMS.md §5.5 cut the outer loop of a randomly sampled square with holes).
    pub inner_margin: f64,
    /// Smallest component (in points) that becomes a loop or chain. Default 8.
    pub min_points: usize,
}

impl Default for LoopParams {
    fn default() -> Self {
        LoopParams { k: 6, close_factor: 5.0, inner_margin: 0.25, min_points: 8 }
    }
}

/// How a loop or chain was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LoopMethod {
    /// The Hamiltonian circuit of an outerplanar block (Algorithm 1).
    HamiltonianCircuit,
    /// A chain of blocks ordered by the 1D barycentric map and closed across its ends.
    ClosedChain,
    /// A chain whose ends are too far apart to close.
    OpenChain,
    /// A block that is not outerplanar, ordered by the 1D map; some steps are not graph edges.
    NotOuterplanar,
}

/// One extracted loop or chain, in the numbering of the boundary points.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RawLoop {
    pub vertices: Vec<u32>,
    pub closed: bool,
    pub method: LoopMethod,
    /// Points of the component that are not on the loop.
    pub left_out: usize,
    /// Steps of the loop that are not edges of the graph.
    pub non_edges: usize,
}

/// What the graph stages did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct GraphCounts {
    /// Edges of `G_k(B)`.
    pub knn_edges: usize,
    /// Edges of its Gabriel subgraph.
    pub gabriel_edges: usize,
    /// Gabriel edges removed as inner edges.
    pub inner_edges_removed: usize,
    /// Connected components after the removal.
    pub components: usize,
    /// Components, or loops after thinning, smaller than [`LoopParams::min_points`] (left out).
    pub small_components: usize,
    /// Non-essential edges deleted by the optimization step.
    pub pruned_edges: usize,
    /// Loop vertices dropped as not exposed (`detect::exposed`, Delaunay criterion only).
    pub unexposed: usize,
    /// Places where an open chain was cut because it jumped (a step longer than
    /// [`LoopParams::close_factor`] median steps).
    pub chain_cuts: usize,
}

/// The loops of the boundary points `b` (positions) with normals `nb` (any sign), where `cloud`
/// indexes all points and `is_boundary` flags them.
pub(crate) fn extract(
    b: &[Point3],
    normals: &[Vector3],
    b_ids: &[u32],
    cloud: &KdTree,
    cloud_nb: &Neighbourhoods,
    is_boundary: &[bool],
    params: &LoopParams,
) -> (Vec<RawLoop>, GraphCounts) {
    let mut counts = GraphCounts::default();
    if b.len() < 3 {
        return (Vec::new(), counts);
    }
    let tree = KdTree::new(b).expect("finite points");
    let k = params.k.clamp(1, b.len() - 1);
    let nb = compute(&tree, Neighbourhood::Knn { k }, &NoProgress).expect("k < |B|");
    let knn = CsrGraph::from_neighbourhoods(&nb);
    drop(nb);
    let edges: Vec<[u32; 2]> = knn.edges().collect();
    counts.knn_edges = edges.len();
    let gabriel = gabriel_subgraph(b, &edges, &tree).expect("edges are in range");
    counts.gabriel_edges = gabriel.len();
    let all = cloud.points();
    let kept: Vec<[u32; 2]> = gabriel
        .par_iter()
        .map_init(Vec::new, |found: &mut Vec<Neighbour>, &[i, j]| {
            let (pa, pb) = (b[i as usize], b[j as usize]);
            let len = pa.distance(pb);
            let mut n = normals[i as usize];
            let nj = normals[j as usize];
            n += if n.dot(nj) < 0.0 { -nj } else { nj };
            let nu = ((pb - pa) / len.max(f64::MIN_POSITIVE)).cross(n.normalize_or_zero()).normalize_or_zero();
            if nu == Vector3::ZERO || len == 0.0 {
                return Some([i, j]);
            }
            let m = (pa + pb) * 0.5;
            cloud.ball(m, len, None, found);
            let margin = params.inner_margin * len;
            let (mut left, mut right) = (false, false);
            let t = (pb - pa) / len;
            for q in found.iter().filter(|q| !is_boundary[q.index as usize]) {
                let d = all[q.index as usize] - m;
                // Only the slab across the edge: points beside it, not beyond its ends (where a
                // bending boundary or a missed boundary point would otherwise count).
                if t.dot(d).abs() > 0.5 * len {
                    continue;
                }
                let side = nu.dot(d);
                left |= side > margin;
                right |= side < -margin;
            }
            (!(left && right)).then_some([i, j])
        })
        .flatten()
        .collect();
    counts.inner_edges_removed = gabriel.len() - kept.len();
    let graph = CsrGraph::from_edges(b.len(), &kept).expect("edges are in range");
    let components = connected_components(&graph);
    counts.components = components.count;
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); components.count];
    for (v, &c) in components.labels.iter().enumerate() {
        members[c as usize].push(v as u32);
    }
    let results: Vec<Option<(RawLoop, usize)>> = members
        .par_iter()
        .map(|vs| {
            if vs.len() < params.min_points.max(3) {
                return None;
            }
            let thin = Thinning { points: all, neighbourhoods: cloud_nb, is_boundary, b_ids };
            component_loop(b, b_ids, &graph, vs, params, &thin)
        })
        .collect();
    counts.small_components = results.iter().filter(|r| r.is_none()).count();
    let mut loops = Vec::new();
    for (l, pruned) in results.into_iter().flatten() {
        counts.pruned_edges += pruned;
        if l.vertices.len() < params.min_points.max(3) {
            counts.small_components += 1;
            continue;
        }
        loops.push(l);
    }
    (loops, counts)
}

/// The loop of one component (`vs`: its vertices, sorted), and the number of edges pruned.
fn component_loop(
    b: &[Point3],
    b_ids: &[u32],
    graph: &CsrGraph,
    vs: &[u32],
    params: &LoopParams,
    thin: &Thinning<'_>,
) -> Option<(RawLoop, usize)> {
    let local = |v: u32| vs.binary_search(&v).expect("a member") as u32;
    // Edge list of the component, by length (longest first; ties by the input indices).
    let mut edges: Vec<(f64, [u32; 2])> = vs
        .iter()
        .flat_map(|&v| {
            graph.neighbours(v as usize).iter().filter(move |&&w| w > v).map(move |&w| {
                let d = b[v as usize].distance(b[w as usize]);
                (d, [local(v), local(w)])
            })
        })
        .collect();
    let key = |e: &[u32; 2]| {
        let (a, c) = (b_ids[vs[e[0] as usize] as usize], b_ids[vs[e[1] as usize] as usize]);
        (a.min(c), a.max(c))
    };
    edges.sort_by(|x, y| y.0.total_cmp(&x.0).then_with(|| key(&x.1).cmp(&key(&y.1))));
    let m = vs.len();
    let mut degree = vec![0usize; m];
    for (_, [a, c]) in &edges {
        degree[*a as usize] += 1;
        degree[*c as usize] += 1;
    }
    let mut alive = vec![true; edges.len()];
    // Spurs first: remove degree-1 vertices until none is left.
    let mut incident: Vec<Vec<usize>> = vec![Vec::new(); m];
    for (e, (_, [a, c])) in edges.iter().enumerate() {
        incident[*a as usize].push(e);
        incident[*c as usize].push(e);
    }
    let mut stack: Vec<u32> = (0..m as u32).filter(|&v| degree[v as usize] == 1).collect();
    while let Some(v) = stack.pop() {
        if degree[v as usize] != 1 {
            continue;
        }
        if let Some(&e) = incident[v as usize].iter().find(|&&e| alive[e]) {
            alive[e] = false;
            let [a, c] = edges[e].1;
            degree[a as usize] -= 1;
            degree[c as usize] -= 1;
            let other = if a == v { c } else { a };
            if degree[other as usize] == 1 {
                stack.push(other);
            }
        }
    }
    // The optimization step: longest non-essential edges first.
    let mut pruned = 0;
    for (e, (_, [a, c])) in edges.iter().enumerate() {
        if alive[e] && degree[*a as usize] > 2 && degree[*c as usize] > 2 {
            alive[e] = false;
            degree[*a as usize] -= 1;
            degree[*c as usize] -= 1;
            pruned += 1;
        }
    }
    let kept: Vec<[u32; 2]> = edges.iter().zip(&alive).filter(|(_, &a)| a).map(|(e, _)| e.1).collect();
    let g = CsrGraph::from_edges(m, &kept).expect("local edges");
    let blocks = biconnected_components(&g);
    let (largest, size) = (0..blocks.len())
        .map(|i| (i, blocks.vertices[i].len()))
        .max_by(|x, y| x.1.cmp(&y.1).then(y.0.cmp(&x.0)))
        .unwrap_or((0, 0));
    let in_graph = (0..m).filter(|&v| degree[v] > 0).count();
    let to_global =
        |order: &[u32], sub: &[u32]| -> Vec<u32> { order.iter().map(|&i| vs[sub[i as usize] as usize]).collect() };
    if size >= 3 && 2 * size >= in_graph {
        // One block carries the loop.
        let sub = &blocks.vertices[largest];
        let sub_local = |v: u32| sub.binary_search(&v).expect("a block vertex") as u32;
        let block_edges: Vec<[u32; 2]> =
            blocks.edges[largest].iter().map(|e| [sub_local(e[0]), sub_local(e[1])]).collect();
        let bg = CsrGraph::from_edges(sub.len(), &block_edges).expect("block edges");
        let (order, method) = match hamiltonian_cycle(&bg, Weights::Uniform) {
            Ok(cycle) => (cycle, LoopMethod::HamiltonianCircuit),
            Err(_) => (
                circuit_walk(&bg, &sub.iter().map(|&v| b[vs[v as usize] as usize]).collect::<Vec<_>>()),
                LoopMethod::NotOuterplanar,
            ),
        };
        let non_edges = steps_off_graph(&bg, &order, true);
        let vertices = thin.apply(b, smooth(b, graph, to_global(&order, sub), true), true);
        return Some((RawLoop { left_out: m - vertices.len(), vertices, closed: true, method, non_edges }, pruned));
    }
    let (sub, sub_edges, sg, pts, order) = if 2 * in_graph < m {
        // Mostly trees (a loop broken by missed points is a path, which the spur removal eats
        // whole): the chain is a longest shortest path of the whole component; what hangs off
        // it is left out.
        let all_edges: Vec<[u32; 2]> = edges.iter().map(|e| e.1).collect();
        let sg = CsrGraph::from_edges(m, &all_edges).expect("local edges");
        let pts: Vec<Point3> = vs.iter().map(|&v| b[v as usize]).collect();
        let order = crate::graph::double_sweep_path(&sg, &pts, 0);
        ((0..m as u32).collect::<Vec<u32>>(), all_edges, sg, pts, order)
    } else {
        // A chain of blocks: order the vertices still in the graph by the 1D map between its
        // ends.
        let sub: Vec<u32> = (0..m as u32).filter(|&v| degree[v as usize] > 0).collect();
        let sub_local = |v: u32| sub.binary_search(&v).expect("a vertex in the graph") as u32;
        let sub_edges: Vec<[u32; 2]> = kept.iter().map(|e| [sub_local(e[0]), sub_local(e[1])]).collect();
        let sg = CsrGraph::from_edges(sub.len(), &sub_edges).expect("sub edges");
        let pts: Vec<Point3> = sub.iter().map(|&v| b[vs[v as usize] as usize]).collect();
        let order = chain_order(&sg, &pts);
        (sub, sub_edges, sg, pts, order)
    };
    if order.len() < 3 {
        return None;
    }
    let non_edges = steps_off_graph(&sg, &order, false);
    let mut lengths: Vec<f64> = sub_edges.iter().map(|e| pts[e[0] as usize].distance(pts[e[1] as usize])).collect();
    let median = median(&mut lengths).unwrap_or(0.0);
    let gap = pts[order[0] as usize].distance(pts[order[order.len() - 1] as usize]);
    let closed = gap <= params.close_factor * median;
    let vertices = thin.apply(b, smooth(b, graph, to_global(&order, &sub), closed), closed);
    let method = if closed { LoopMethod::ClosedChain } else { LoopMethod::OpenChain };
    Some((RawLoop { left_out: m - vertices.len(), vertices, closed, method, non_edges }, pruned))
}

/// Cuts every open chain where a step is longer than `close_factor` times its median step (the
/// scale at which chain ends are joined): such a step jumps across the surface between two
/// pieces that happen to share a graph component, and a chain that jumps is not a boundary
/// curve. Pieces with fewer than `min_points` vertices are left out. Returns the loops and
/// chains, the number of cuts and the number of pieces left out.
pub(crate) fn split_jumps(
    raw: Vec<RawLoop>,
    b: &[Point3],
    close_factor: f64,
    min_points: usize,
) -> (Vec<RawLoop>, usize, usize) {
    let (mut out, mut cuts, mut dropped) = (Vec::with_capacity(raw.len()), 0, 0);
    for r in raw {
        if r.closed || r.vertices.len() < 4 {
            out.push(r);
            continue;
        }
        let step = |i: usize| b[r.vertices[i] as usize].distance(b[r.vertices[i + 1] as usize]);
        let mut steps: Vec<f64> = (0..r.vertices.len() - 1).map(step).collect();
        let limit = close_factor * median(&mut steps).expect("at least three steps");
        let mut start = 0;
        let mut pieces = Vec::new();
        for i in 0..r.vertices.len() - 1 {
            if step(i) > limit {
                pieces.push(r.vertices[start..=i].to_vec());
                start = i + 1;
            }
        }
        if pieces.is_empty() {
            out.push(r);
            continue;
        }
        pieces.push(r.vertices[start..].to_vec());
        cuts += pieces.len() - 1;
        for vertices in pieces {
            if vertices.len() < min_points {
                dropped += 1;
                continue;
            }
            // The whole chain's off-graph steps, capped by the piece's steps: like non_edges of
            // any loop after the vertex filters, an upper estimate.
            let non_edges = r.non_edges.min(vertices.len() - 1);
            out.push(RawLoop { vertices, closed: false, method: r.method, left_out: r.left_out, non_edges });
        }
    }
    (out, cuts, dropped)
}

/// Steps of `order` (cyclic when `closed`) that are not edges of `g`.
fn steps_off_graph(g: &CsrGraph, order: &[u32], closed: bool) -> usize {
    let n = order.len();
    let steps = if closed { n } else { n.saturating_sub(1) };
    (0..steps).filter(|&i| g.neighbours(order[i] as usize).binary_search(&order[(i + 1) % n]).is_err()).count()
}

/// The vertices of the connected graph `g` ordered by the 1D barycentric map (uniform weights)
/// with 0 and 1 at the ends of a longest shortest path (Algorithm 4's map).
fn chain_order(g: &CsrGraph, p: &[Point3]) -> Vec<u32> {
    let n = g.len();
    let (a, _) = farthest_vertex(g, p, 0);
    let (z, _) = farthest_vertex(g, p, a);
    let mut order: Vec<u32> = (0..n as u32).collect();
    if a == z {
        return order;
    }
    let stencils = Stencils::from_graph(g);
    let params = ConvexMapParams { weights: WeightKind::Uniform, ..ConvexMapParams::default() };
    let phi: Vec<f64> = match convex_combination_map(p, &stencils, &[a, z], &[[0.0, 0.0], [1.0, 0.0]], &params) {
        Ok(map) => map.uv.iter().map(|t| t[0]).collect(),
        // A vertex not reached from the ends (cannot happen in a connected graph): by hops.
        Err(_) => (0..n).map(|v| v as f64).collect(),
    };
    order.sort_by(|&x, &y| phi[x as usize].total_cmp(&phi[y as usize]).then(x.cmp(&y)));
    order
}

/// A circuit through a biconnected block that is not outerplanar (a band that splits into parallel
/// paths for a stretch): the 1D barycentric map with 0 at a degree-2 vertex `s` and 1 at a
/// neighbour `t` (as in Algorithm 1; the edge `st` is on every circuit) orders the vertices, and
/// the walk from `s` in that order steps only to vertices adjacent to where it is, skipping the
/// others (the parallel path's vertices, left out as interior points).
fn circuit_walk(g: &CsrGraph, p: &[Point3]) -> Vec<u32> {
    let n = g.len();
    let s = (0..n as u32).find(|&v| g.degree(v as usize) == 2).unwrap_or(0);
    let Some(&t) = g.neighbours(s as usize).last() else {
        return vec![s];
    };
    let stencils = Stencils::from_graph(g);
    let params = ConvexMapParams { weights: WeightKind::Uniform, ..ConvexMapParams::default() };
    let Ok(map) = convex_combination_map(p, &stencils, &[s, t], &[[0.0, 0.0], [1.0, 0.0]], &params) else {
        return chain_order(g, p);
    };
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&x, &y| map.uv[x as usize][0].total_cmp(&map.uv[y as usize][0]).then(x.cmp(&y)));
    let mut walk = vec![order[0]];
    for &v in &order[1..] {
        let here = *walk.last().expect("not empty");
        if g.neighbours(here as usize).binary_search(&v).is_ok() {
            walk.push(v);
        }
    }
    walk
}

/// Drops the loop vertices that sit within 0.1 of the length of a graph edge joining their two
/// neighbours on the loop (module docs, step 6); one pass.
fn smooth(b: &[Point3], graph: &CsrGraph, vertices: Vec<u32>, closed: bool) -> Vec<u32> {
    let n = vertices.len();
    if n <= 4 {
        return vertices;
    }
    let mut keep = vec![true; n];
    let inner = if closed { 0..n } else { 1..n - 1 };
    for i in inner {
        let (u, v, w) = (vertices[(i + n - 1) % n], vertices[i], vertices[(i + 1) % n]);
        if !keep[(i + n - 1) % n] || graph.neighbours(u as usize).binary_search(&w).is_err() {
            continue;
        }
        let (pu, pv, pw) = (b[u as usize], b[v as usize], b[w as usize]);
        let uw = pw - pu;
        let len2 = uw.length_squared();
        if len2 == 0.0 {
            continue;
        }
        let t = ((pv - pu).dot(uw) / len2).clamp(0.0, 1.0);
        if (pu + uw * t).distance(pv) < 0.1 * len2.sqrt() {
            keep[i] = false;
        }
    }
    vertices.into_iter().zip(keep).filter(|(_, k)| *k).map(|(v, _)| v).collect()
}

/// What the band thinning needs (module docs, step 7): the whole cloud, its neighbourhoods and
/// the boundary flags.
struct Thinning<'a> {
    points: &'a [Point3],
    neighbourhoods: &'a Neighbourhoods,
    is_boundary: &'a [bool],
    b_ids: &'a [u32],
}

/// Largest offset towards the surface, relative to `|uw|`, of a vertex `v` that is kept between
/// its loop neighbours `u` and `w`. A vertex on the rim of a hole of radius `r` sits about
/// `|uw| / 8r` inside (0.025 for a hole of ten spacings), a second-row vertex 0.2–0.5. Measured on
/// the jittered discs of `tests/boundary.rs` (precision / lowest recall of the outermost row):
/// 0.12 → 0.90–0.97 / 0.943, 0.13 → 0.88–0.95 / 0.958, 0.15 → 0.84–0.92 / 0.982, 0.3 → 0.76–0.81 /
/// 0.993.
const BAND_OFFSET: f64 = 0.13;
/// Longest step, relative to the loop's median step, that dropping a vertex may create.
const BAND_MAX_STEP: f64 = 2.0;
/// Thinning passes at most.
const BAND_PASSES: usize = 8;

impl Thinning<'_> {
    /// Drops the loop vertices of a band's inner row (module docs, step 7) until none is left.
    fn apply(&self, b: &[Point3], mut vertices: Vec<u32>, closed: bool) -> Vec<u32> {
        for _ in 0..BAND_PASSES {
            let n = vertices.len();
            if n <= 4 {
                break;
            }
            let mut lengths: Vec<f64> =
                (0..n).map(|i| b[vertices[i] as usize].distance(b[vertices[(i + 1) % n] as usize])).collect();
            let median = median(&mut lengths).expect("more than four vertices");
            let mut keep = vec![true; n];
            let inner = if closed { 0..n } else { 1..n - 1 };
            for i in inner {
                let (iu, iw) = ((i + n - 1) % n, (i + 1) % n);
                if !keep[iu] {
                    continue;
                }
                let (u, v, w) = (b[vertices[iu] as usize], b[vertices[i] as usize], b[vertices[iw] as usize]);
                let uw = w - u;
                let len = uw.length();
                if len == 0.0 || len > BAND_MAX_STEP * median {
                    continue;
                }
                // Towards the surface: the centroid of v's neighbours that are not boundary points.
                let id = self.b_ids[vertices[i] as usize] as usize;
                let (mut c, mut count) = (Point3::ZERO, 0usize);
                for &j in self.neighbourhoods.of(id) {
                    if !self.is_boundary[j as usize] {
                        c += self.points[j as usize];
                        count += 1;
                    }
                }
                if count == 0 {
                    continue;
                }
                let t = uw / len;
                let foot = u + t * (v - u).dot(t);
                let inward = c / count as f64 - v;
                let inward = inward - t * inward.dot(t);
                if inward.length() == 0.0 {
                    continue;
                }
                if (v - foot).dot(inward.normalize()) < -BAND_OFFSET * len {
                    // v lies beyond uw on the open side: an outer-row vertex, kept.
                    continue;
                }
                if (foot - v).dot(inward.normalize()) < -BAND_OFFSET * len {
                    keep[i] = false;
                }
            }
            if keep.iter().all(|&k| k) {
                break;
            }
            vertices = vertices.into_iter().zip(keep).filter(|(_, k)| *k).map(|(v, _)| v).collect();
        }
        vertices
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(vertices: Vec<u32>, closed: bool) -> RawLoop {
        RawLoop { vertices, closed, method: LoopMethod::OpenChain, left_out: 0, non_edges: 0 }
    }

    #[test]
    fn open_chains_are_cut_where_they_jump() {
        // 0..10 one apart, then a jump of 20, then 10..13 one apart again.
        let b: Vec<Point3> =
            (0..14).map(|i| Point3::new(if i < 10 { i as f64 } else { 19.0 + i as f64 }, 0.0, 0.0)).collect();
        let all: Vec<u32> = (0..14).collect();
        let (out, cuts, dropped) = split_jumps(vec![chain(all.clone(), false)], &b, 5.0, 3);
        assert_eq!((cuts, dropped), (1, 0));
        assert_eq!(
            out.iter().map(|r| r.vertices.clone()).collect::<Vec<_>>(),
            vec![(0..10).collect::<Vec<u32>>(), (10..14).collect()]
        );
        assert!(out.iter().all(|r| !r.closed));
        // A piece below min_points is left out and counted.
        let (out, cuts, dropped) = split_jumps(vec![chain(all.clone(), false)], &b, 5.0, 5);
        assert_eq!((out.len(), cuts, dropped), (1, 1, 1));
        // Closed loops and chains without a jump are kept as they are.
        let even: Vec<u32> = (0..10).collect();
        let input = vec![chain(all, true), chain(even, false)];
        let (out, cuts, dropped) = split_jumps(input.clone(), &b, 5.0, 3);
        assert_eq!((out, cuts, dropped), (input, 0, 0));
    }
}
