//! Consistent normal orientation (Hoppe et al., *Surface reconstruction from unorganized
//! points*, SIGGRAPH 1992, §3.3), and orientation towards a viewpoint.
//!
//! [`orient_mst`]:
//!
//! 1. Graph: the symmetrized neighbourhood graph (`{i, j}` when either is a neighbour of the
//!    other), each edge once. With [`orient_mst_with_primary`] an edge is *primary* when `j` is
//!    among the first `primary_k` neighbours of `i` or vice versa; the others are *secondary*
//!    and only join what the primary edges leave unconnected (weight offset, step 3).
//! 2. Consistency of `{i, j}` with `e` the unit edge direction: `c = n_i · n_j − 2 (n_i · e)(n_j · e)`,
//!    the dot product of `n_j` with `n_i` mirrored across the plane orthogonal to `e`. On a
//!    circle through both points (the symmetric osculating circle of the chord) the mirrored
//!    `n_i` *is* `n_j`, so `c` stays near ±1 across strongly curved parts where Hoppe's plain
//!    `n_i · n_j` goes to 0 or changes sign, and it is `+1` for consistently oriented normals
//!    on the two sides of a thin sheet (`n_j = −n_i`, `e ∥ n_i`), where the plain dot product
//!    propagates the wrong sign. For nearby points on a smooth surface (`n · e ≈ 0`) it is
//!    Hoppe's `n_i · n_j`. This is [`Consistency::Mirrored`], the default; with
//!    [`orient_mst_with`] Hoppe's plain `c = n_i · n_j` ([`Consistency::Plain`]) instead, which
//!    [`crate::normals::estimate_normals`] picks on noisy clouds (see
//!    [`crate::normals::consistency_for`]): noise of the order of the spacing makes steep edges
//!    between parallel normals, which the mirror calls opposite. Weight: `1 − |c|` plus the
//!    tangent-plane term `TANGENT_WEIGHT · ((n_i · e)² + (n_j · e)²) / 2` (see
//!    [`TANGENT_WEIGHT`]).
//! 3. The minimum spanning forest (Kruskal, deterministic `(weight, i, j)` ties,
//!    [`crate::graph::minimum_spanning_forest`]).
//! 4. Per tree (connected component): the root is the point of largest `x` (smallest index on
//!    ties). Its normal is made to point to `+x` — at the extreme point in `x` of a closed
//!    surface the outward normal is `+x`; if `|n_x| < 1e-6` (an open surface seen edge-on), away
//!    from the component's centroid instead.
//! 5. Breadth-first propagation from the root without recursion: a child's normal is flipped
//!    when its consistency `c` with its parent's (already oriented) normal is negative.
//! 6. Side by flux: per component, `F = Σ n̂_i · (p_i − c)` over its points (`c` the centroid).
//!    For the outward normals of a closed surface the flux integral is `3 V > 0` (divergence
//!    theorem), whatever the genus, so a component with `F < 0` is reversed as a whole, when
//!    `|F|` is at least [`FLUX_MARGIN`] of `Σ |n̂_i · (p_i − c)|`; flat open patches (flux ≈ 0)
//!    keep the root rule's side. Why: one point decides in step 4, and on noisy data its normal
//!    can be poor; the flux is a vote of all points. (1M-point torus with noise 0.1% of the
//!    diagonal: the root rule alone left 97% of the normals consistently *inward*.)
//!
//! Measured choice (elephant.off vertices, 2775 points, k = 6): wrong orientations out of 2775
//! were 279–303 for plain Hoppe, 5–6 with the tangent term, 2–5 with tangent term and mirrored
//! consistency; larger `k` on this sparse model gives 10–40 for every variant (see the report in
//! `tests/normals.rs`). Letting all oriented neighbours vote instead of the parent alone was
//! tried and was not better.
//!
//! Primary edges (measured with [`crate::normals::estimate_normals`], PCA `k = 16`, elephant):
//! the tree on all 16-neighbour edges orients 98.59% outward, on the 6 nearest (plus secondary
//! edges for connectivity) 99.57%; with adaptive PCA ([`crate::normals::PcaScale::Adaptive`])
//! 98.99% and 99.86%. The longer edges reach across the trunk and legs more often than the
//! tangent term can veto. Sphere, torus and bunny00 are 100% either way.
//!
//! Failure modes: sheets thinner than the neighbourhood radius (both sides join in one
//! neighbourhood) and sharp edges can make a whole branch of the tree flip; open surfaces have no
//! "outward" and get the root rule's side; flagged (degenerate) normals take an arbitrary side.
//! Everything is sequential after the parallel weight computation and sort, and deterministic.

use rayon::prelude::*;

use super::NormalsError;
use crate::graph::{minimum_spanning_forest, CsrGraph, WeightedEdge};
use crate::neighbourhood::Neighbourhoods;
use crate::types::{Point3, Vector3};

/// Weight of the tangent-plane term of the edge weight.
///
/// Hoppe's `1 − |n_i · n_j|` alone cannot tell an edge along the surface from an edge *across* a
/// thin part (from one side of an ear or a leg to the other): there the normals are parallel too,
/// the weight is near 0, and propagating across flips the far side. Edges along a smooth surface
/// are nearly orthogonal to both normals (`n · e ≈ 0`), edges across a thin part nearly parallel
/// (`|n · e| ≈ 1`), so the term `((n_i · e)² + (n_j · e)²) / 2` penalises exactly the edges that
/// propagate wrongly, and vanishes on densely sampled smooth surfaces. Measured on the models of
/// the test suite (see `tests/normals.rs`).
pub const TANGENT_WEIGHT: f64 = 1.0;

/// How [`orient_mst`] measures whether two normals agree across an edge (step 2 of the module
/// docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Consistency {
    /// `n_i · n_j − 2 (n_i · ê)(n_j · ê)`: `n_j` against `n_i` mirrored across the plane
    /// orthogonal to the edge. Right across strongly curved parts and thin sheets, *if* the
    /// normals are accurate and the points lie on the surface; on noise of the order of the
    /// spacing (points displaced along the normal make steep edges between parallel normals) it
    /// calls equal normals opposite. The default of [`orient_mst`].
    #[default]
    Mirrored,
    /// Hoppe's `n_i · n_j`: robust to noise, wrong across thin parts and sharp bends.
    Plain,
}

/// What [`orient_mst`] did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OrientationReport {
    /// The consistency measure used.
    pub consistency: Consistency,
    /// Number of connected components of the neighbourhood graph (trees of the forest).
    pub components: usize,
    /// Root point of each component, in component order (components numbered by their smallest
    /// point index).
    pub roots: Vec<u32>,
    /// Number of points in each component.
    pub component_sizes: Vec<usize>,
    /// Number of normals whose sign was changed.
    pub flipped: usize,
    /// Number of undirected edges of the symmetrized neighbourhood graph.
    pub graph_edges: usize,
    /// Number of tree edges along which the propagation decided with consistency `|c| < 0.5`
    /// (an unreliable step, typically at sharp features or thin parts).
    pub weak_tree_edges: usize,
    /// Number of components whose side was decided by the flux rule (step 6 of [`orient_mst`]):
    /// closed or clearly curved ones. The others kept the root rule's side (step 4).
    pub flux_components: usize,
    /// Number of components the flux rule reversed after propagation from the root.
    pub reversed_components: usize,
}

/// What [`orient_towards_viewpoint`] did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViewpointReport {
    /// Number of normals whose sign was changed.
    pub flipped: usize,
    /// Number of points whose normal is orthogonal to the line of sight within `1e-9`
    /// (the side chosen there is arbitrary).
    pub tangential: usize,
}

fn check_lengths(points: &[Point3], normals: &[Vector3]) -> Result<(), NormalsError> {
    if points.len() != normals.len() {
        return Err(NormalsError::NormalsMismatch { points: points.len(), normals: normals.len() });
    }
    if let Some(point) = crate::types::first_non_finite(points) {
        return Err(NormalsError::NonFinite { point });
    }
    if let Some(point) = normals.iter().position(|n| !n.is_finite()) {
        return Err(NormalsError::NonFiniteNormal { point });
    }
    Ok(())
}

/// The consistency of `n_i` and `n_j` across the edge `d = p_j − p_i`, in `[-1, 1]` for unit
/// normals: [`Consistency::Mirrored`] `n_i · n_j − 2 (n_i · d̂)(n_j · d̂)` (the dot product of `n_j`
/// with `n_i` mirrored across the plane orthogonal to `d`), [`Consistency::Plain`] `n_i · n_j`.
/// Symmetric in `i` and `j`, and odd in each normal's sign.
#[inline]
fn consistency(ni: Vector3, nj: Vector3, d: Vector3, rule: Consistency) -> f64 {
    let len2 = d.length_squared();
    let dot = ni.dot(nj);
    match rule {
        Consistency::Mirrored if len2 > 0.0 => dot - 2.0 * ni.dot(d) * nj.dot(d) / len2,
        _ => dot,
    }
}

/// Edge weight `1 − |consistency| + TANGENT_WEIGHT · ((n_i · d̂)² + (n_j · d̂)²) / 2`.
#[inline]
fn edge_weight(points: &[Point3], normals: &[Vector3], i: usize, j: usize, rule: Consistency) -> f64 {
    let (ni, nj) = (normals[i], normals[j]);
    let d = points[j] - points[i];
    let len2 = d.length_squared();
    if len2 == 0.0 {
        return (1.0 - ni.dot(nj).abs()).max(0.0);
    }
    let (a, b) = (ni.dot(d), nj.dot(d));
    let consistency = consistency(ni, nj, d, rule);
    (1.0 - consistency.abs() + TANGENT_WEIGHT * 0.5 * (a * a + b * b) / len2).max(0.0)
}

/// Step 6 of [`orient_mst`] decides a component's side only when its flux `Σ n̂_i · (p_i − c)`
/// is at least this fraction of `Σ |n̂_i · (p_i − c)|`; below it (flat or nearly flat open
/// patches, where the flux is about zero) the root rule stands. Closed surfaces are far above it
/// (sphere 1, the torus of the tests ≈ 0.6; by the divergence theorem the flux of the outward
/// normals is `3 V > 0`).
pub const FLUX_MARGIN: f64 = 0.05;

/// Chunk of points per parallel task when generating edges.
const CHUNK: usize = 4096;

/// Orients `normals` consistently in place by propagation along a minimum spanning forest of the
/// neighbourhood graph `graph` (see the module docs). Normals need not be unit length.
///
/// Cost: `O(E log E)` with `E ≤ n k` edges (parallel sort), then `O(n + E)` sequential.
///
/// # Errors
/// [`NormalsError::NormalsMismatch`] / [`NormalsError::NeighbourhoodMismatch`] for arrays of the
/// wrong length, [`NormalsError::NonFinite`] / [`NormalsError::NonFiniteNormal`] naming the first
/// bad point, [`NormalsError::NeighbourOutOfRange`] for a bad neighbour index.
///
/// # Example
/// ```
/// use pointweave::neighbourhood::{compute, Neighbourhood};
/// use pointweave::normals::orient_mst;
/// use pointweave::progress::NoProgress;
/// use pointweave::spatial::BruteForce;
/// use pointweave::{Point3, Vector3};
///
/// // A flat grid with alternating normal signs becomes consistent.
/// let points: Vec<Point3> = (0..36).map(|i| Point3::new((i % 6) as f64, (i / 6) as f64, 0.0)).collect();
/// let mut normals: Vec<Vector3> = (0..36).map(|i| if i % 2 == 0 { Vector3::Z } else { -Vector3::Z }).collect();
/// let index = BruteForce::new(&points).unwrap();
/// let nb = compute(&index, Neighbourhood::Knn { k: 6 }, &NoProgress).unwrap();
/// let report = orient_mst(&points, &mut normals, &nb).unwrap();
/// assert_eq!(report.components, 1);
/// assert!(normals.iter().all(|n| *n == normals[0]));
/// ```
pub fn orient_mst(
    points: &[Point3],
    normals: &mut [Vector3],
    graph: &Neighbourhoods,
) -> Result<OrientationReport, NormalsError> {
    orient_mst_with_primary(points, normals, graph, usize::MAX)
}

/// Added to the weight of a secondary edge (see [`orient_mst_with_primary`]); larger than any
/// primary weight (at most 2), so Kruskal takes every useful primary edge first.
const SECONDARY_OFFSET: f64 = 4.0;

/// [`orient_mst`] where only the edges between a point and its first `primary_k` neighbours
/// (of either endpoint's list) are *primary*; the other edges of `graph` are taken into the tree
/// only where the primary edges leave parts unconnected (their weight is offset by a constant
/// larger than any primary weight, so the forest is a minimum spanning forest of the primary
/// graph, joined by the lightest secondary edges). The components are those of the whole
/// `graph`. `primary_k ≥` the neighbourhood size is [`orient_mst`].
///
/// # Errors
/// As [`orient_mst`].
pub fn orient_mst_with_primary(
    points: &[Point3],
    normals: &mut [Vector3],
    graph: &Neighbourhoods,
    primary_k: usize,
) -> Result<OrientationReport, NormalsError> {
    orient_mst_with(points, normals, graph, primary_k, Consistency::Mirrored)
}

/// [`orient_mst_with_primary`] with a choice of the edge consistency (see [`Consistency`]).
///
/// # Errors
/// As [`orient_mst`].
pub fn orient_mst_with(
    points: &[Point3],
    normals: &mut [Vector3],
    graph: &Neighbourhoods,
    primary_k: usize,
    rule: Consistency,
) -> Result<OrientationReport, NormalsError> {
    check_lengths(points, normals)?;

    let n = points.len();
    if graph.len() != n {
        return Err(NormalsError::NeighbourhoodMismatch { points: n, neighbourhoods: graph.len() });
    }
    if let Some((point, neighbour)) = graph.first_out_of_range(n) {
        return Err(NormalsError::NeighbourOutOfRange { point, neighbour: neighbour as usize });
    }
    if n == 0 {
        return Ok(OrientationReport::default());
    }
    let normals_ro: &[Vector3] = normals;
    // Each undirected edge once: from i's list when i < j, or when j < i and i is not in j's
    // list (so it will not be produced from there).
    let chunks: Vec<Vec<WeightedEdge>> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut out = Vec::new();
            for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                for (rank, &j) in graph.of(i).iter().enumerate() {
                    let ju = j as usize;
                    if ju == i {
                        continue;
                    }
                    let theirs = graph.of(ju);
                    let primary = if ju < i {
                        // Produced from j's list if i is in it.
                        match theirs.iter().position(|&x| x as usize == i) {
                            Some(_) => continue,
                            None => rank < primary_k,
                        }
                    } else {
                        rank < primary_k || theirs[..theirs.len().min(primary_k)].contains(&(i as u32))
                    };
                    let (a, b) = if i < ju { (i, ju) } else { (ju, i) };
                    let mut weight = edge_weight(points, normals_ro, a, b, rule);
                    if !primary {
                        weight += SECONDARY_OFFSET;
                    }
                    out.push(WeightedEdge { i: a as u32, j: b as u32, weight });
                }
            }
            out
        })
        .collect();
    let mut edges = Vec::with_capacity(chunks.iter().map(Vec::len).sum());
    for c in chunks {
        edges.extend(c);
    }
    let graph_edges = edges.len();
    let forest = minimum_spanning_forest(n, &edges)?;
    drop(edges);
    let tree_pairs: Vec<[u32; 2]> = forest.edges.iter().map(|e| [e.i, e.j]).collect();
    let tree = CsrGraph::from_edges(n, &tree_pairs)?;

    // Roots (largest x, smallest index on ties) and centroids per component, in point order.
    let components = forest.components;
    let mut roots = vec![u32::MAX; components];
    let mut sizes = vec![0usize; components];
    let mut sums = vec![Vector3::ZERO; components];
    let origin = points[0];
    for (i, p) in points.iter().enumerate() {
        let c = forest.labels[i] as usize;
        sizes[c] += 1;
        sums[c] += *p - origin;
        let r = roots[c];
        if r == u32::MAX || p.x > points[r as usize].x {
            roots[c] = i as u32;
        }
    }

    let mut changed = vec![false; n];
    let mut weak_tree_edges = 0usize;
    let mut visited = vec![false; n];
    let mut queue: Vec<u32> = Vec::new();
    for c in 0..components {
        let root = roots[c] as usize;
        let centroid = origin + sums[c] / sizes[c] as f64;
        let nr = normals[root];
        let side = if nr.x.abs() >= 1e-6 * nr.length() { nr.x } else { nr.dot(points[root] - centroid) };
        if side < 0.0 {
            normals[root] = -nr;
            changed[root] = true;
        }
        visited[root] = true;
        queue.clear();
        queue.push(root as u32);
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head] as usize;
            head += 1;
            let nv = normals[v];
            for &w in tree.neighbours(v) {
                let w = w as usize;
                if visited[w] {
                    continue;
                }
                visited[w] = true;
                let d = consistency(nv, normals[w], points[w] - points[v], rule);
                let scale = (nv.length() * normals[w].length()).max(f64::MIN_POSITIVE);
                if d.abs() < 0.5 * scale {
                    weak_tree_edges += 1;
                }
                if d < 0.0 {
                    normals[w] = -normals[w];
                    changed[w] = true;
                }
                queue.push(w as u32);
            }
        }
    }

    // Step 6: the flux sign per component.
    let mut flux = vec![0.0f64; components];
    let mut flux_abs = vec![0.0f64; components];
    for (i, p) in points.iter().enumerate() {
        let c = forest.labels[i] as usize;
        let centroid = origin + sums[c] / sizes[c] as f64;
        let nn = normals[i].normalize_or_zero();
        let f = nn.dot(*p - centroid);
        flux[c] += f;
        flux_abs[c] += f.abs();
    }
    let decided = |c: usize| flux[c] != 0.0 && flux[c].abs() >= FLUX_MARGIN * flux_abs[c];
    let reversed: Vec<bool> = (0..components).map(|c| decided(c) && flux[c] < 0.0).collect();
    let flux_components = (0..components).filter(|&c| decided(c)).count();
    let reversed_components = reversed.iter().filter(|&&r| r).count();
    if reversed_components > 0 {
        for (i, (normal, changed)) in normals.iter_mut().zip(&mut changed).enumerate() {
            if reversed[forest.labels[i] as usize] {
                *normal = -*normal;
                *changed = !*changed;
            }
        }
    }
    let flipped = changed.iter().filter(|&&c| c).count();
    Ok(OrientationReport {
        consistency: rule,
        components,
        roots,
        component_sizes: sizes,
        flipped,
        graph_edges,
        weak_tree_edges,
        flux_components,
        reversed_components,
    })
}

/// Flips every normal that points away from `viewpoint`, so that `n_i · (viewpoint − p_i) ≥ 0`
/// (e.g. towards the scanner position of a single scan).
///
/// # Errors
/// [`NormalsError::NormalsMismatch`], [`NormalsError::NonFinite`] (a point, or the viewpoint
/// reported as point `points.len()`), [`NormalsError::NonFiniteNormal`].
///
/// # Example
/// ```
/// use pointweave::normals::orient_towards_viewpoint;
/// use pointweave::{Point3, Vector3};
/// let points = [Point3::ZERO, Point3::X];
/// let mut normals = [Vector3::Z, -Vector3::Z];
/// let r = orient_towards_viewpoint(&points, &mut normals, Point3::new(0.0, 0.0, 10.0)).unwrap();
/// assert_eq!((r.flipped, normals[1]), (1, Vector3::Z));
/// ```
pub fn orient_towards_viewpoint(
    points: &[Point3],
    normals: &mut [Vector3],
    viewpoint: Point3,
) -> Result<ViewpointReport, NormalsError> {
    check_lengths(points, normals)?;
    if !viewpoint.is_finite() {
        return Err(NormalsError::NonFinite { point: points.len() });
    }
    let (flipped, tangential) = normals
        .par_iter_mut()
        .zip(points.par_iter())
        .map(|(n, p)| {
            let view = viewpoint - *p;
            let d = n.dot(view);
            let tangential = d.abs() <= 1e-9 * n.length() * view.length();
            if d < 0.0 {
                *n = -*n;
                (1usize, tangential as usize)
            } else {
                (0, tangential as usize)
            }
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    Ok(ViewpointReport { flipped, tangential })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbourhood::{compute, Neighbourhood};
    use crate::progress::NoProgress;
    use crate::spatial::BruteForce;

    #[test]
    fn two_separate_patches_are_two_components_each_oriented_to_plus_x() {
        // Two parallel vertical walls x = 0 and x = 100, normals ±x scrambled.
        let mut points = Vec::new();
        for wall in [0.0, 100.0] {
            for i in 0..25 {
                points.push(Point3::new(wall, (i % 5) as f64, (i / 5) as f64));
            }
        }
        let mut normals: Vec<Vector3> =
            (0..50).map(|i| if (i * 7) % 3 == 0 { Vector3::X } else { Vector3::NEG_X }).collect();
        let index = BruteForce::new(&points).unwrap();
        let nb = compute(&index, Neighbourhood::Knn { k: 4 }, &NoProgress).unwrap();
        let r = orient_mst(&points, &mut normals, &nb).unwrap();
        assert_eq!(r.components, 2);
        assert_eq!(r.component_sizes, vec![25, 25]);
        assert!(normals.iter().all(|n| *n == Vector3::X));
        // Roots: largest x, smallest index on ties.
        assert_eq!(r.roots, vec![0, 25]);
    }

    #[test]
    fn viewpoint_and_errors() {
        let points = [Point3::ZERO, Point3::X, Point3::Y];
        let mut normals = [Vector3::X, Vector3::Z, -Vector3::Z];
        let r = orient_towards_viewpoint(&points, &mut normals, Point3::new(0.0, 0.0, -1.0)).unwrap();
        assert_eq!(r, ViewpointReport { flipped: 1, tangential: 1 });
        assert_eq!(normals[1], -Vector3::Z);
        let mut short = [Vector3::Z];
        assert!(matches!(
            orient_towards_viewpoint(&points, &mut short, Point3::ZERO),
            Err(NormalsError::NormalsMismatch { points: 3, normals: 1 })
        ));
        let mut bad = [Vector3::Z, Vector3::new(f64::NAN, 0.0, 0.0), Vector3::Z];
        assert!(matches!(
            orient_towards_viewpoint(&points, &mut bad, Point3::ZERO),
            Err(NormalsError::NonFiniteNormal { point: 1 })
        ));
        let nb = Neighbourhoods { offsets: vec![0, 1, 1, 1], indices: vec![5], distances: vec![1.0] };
        assert!(matches!(
            orient_mst(&points, &mut normals, &nb),
            Err(NormalsError::NeighbourOutOfRange { point: 0, neighbour: 5 })
        ));
    }
}
