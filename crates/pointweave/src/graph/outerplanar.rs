//! Thesis chapter 4: one-dimensional barycentric maps of outerplanar graphs, the Hamiltonian
//! cycle of a biconnected outerplanar graph, and an outerplanarity test.
//!
//! **Theorem relied on** (the one-dimensional analogue of Tutte's theorem; ALGORITHMS.md §4.1).
//! Let `G` be a biconnected outerplanar graph with Hamiltonian cycle `(v_1, …, v_n)` (its outer
//! face; unique). Fix `φ(v_1) = 0`, `φ(v_n) = 1` for an edge `v_n v_1` of the cycle, and let every
//! other vertex be a strictly positive convex combination of all its neighbours,
//! `φ(v) = Σ_u w_vu φ(u)`, `w_vu > 0`, `Σ_u w_vu = 1`. Then `φ(v_1) < φ(v_2) < … < φ(v_n)`: the
//! map is strictly monotone along the Hamiltonian path. (A chord `v_a v_b` splits `G`; the
//! vertices strictly between `a` and `b` have no neighbours outside `[a, b]`; induction with the
//! discrete maximum principle.) A vertex of degree 2 always exists in a biconnected outerplanar
//! graph with `n ≥ 3`, and both its edges lie on the cycle, so `v_1` = a degree-2 vertex and
//! `v_n` = one of its neighbours.
//!
//! [`hamiltonian_cycle`] (Algorithm 1, HAMILTONIAN CYCLE): fix `φ` at such a pair, solve the
//! system for the other vertices, sort by `φ`. The solve is exact Gaussian elimination in a
//! degree-≤2 order (series–parallel reduction): eliminating a vertex with at most two unknown
//! neighbours adds at most one coupling, and the graph minus the two fixed vertices has
//! treewidth ≤ 2, so such a vertex always exists while the input is outerplanar; the cost is
//! `O(n log d)`, with no fill beyond one edge per step and no iteration tolerance. The system is a
//! row-diagonally-dominant M-matrix, so elimination without pivoting is stable. A stuck
//! elimination means the graph is not outerplanar. The sorted order is then *checked*, not
//! trusted: consecutive vertices must be adjacent (the closing edge `t s` is one by choice), so a
//! returned cycle is always a Hamiltonian cycle of the input. No threshold on the gaps of `φ` is
//! used: nested chords can make them far smaller than `1e-12` in a large, valid graph.
//!
//! [`test_outerplanar`] (Algorithm 2, TEST OUTERPLANAR): per block ([`biconnected_components`];
//! a graph is outerplanar iff each of its blocks is): quick rejects (`m > 2n − 3`, no degree-2
//! vertex), the order of Algorithm 1, a check that it is a Hamiltonian cycle, and a stack sweep
//! that no two chords cross with respect to it. Passing means the order is an outerplanar
//! embedding; failing means the graph is not outerplanar (were it, the theorem makes the order
//! its unique Hamiltonian cycle, without crossing chords).

use std::collections::BTreeMap;

use super::{biconnected_components, CsrGraph};

/// Why [`hamiltonian_cycle`] found no cycle.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OuterplanarError {
    /// Fewer than three vertices with edges, so no cycle.
    #[error("a Hamiltonian cycle needs at least 3 vertices, the graph has {vertices}")]
    TooSmall {
        /// Number of vertices.
        vertices: usize,
    },
    /// No vertex of degree 2: not a biconnected outerplanar graph.
    #[error("no vertex has degree 2, so the graph is not biconnected outerplanar")]
    NoDegreeTwoVertex,
    /// A vertex with no edge, or the graph is not biconnected (a cut vertex).
    #[error("the graph is not biconnected: vertex {vertex} is a cut vertex or isolated")]
    NotBiconnected {
        /// The offending vertex.
        vertex: u32,
    },
    /// The elimination found no vertex with at most two unknown neighbours (treewidth > 2).
    #[error("not outerplanar: every remaining vertex has 3 or more unknown neighbours (e.g. vertex {vertex})")]
    NotOuterplanar {
        /// A vertex of the stuck remainder.
        vertex: u32,
    },
    /// The order by `φ` is not a cycle of the graph (consecutive vertices not adjacent).
    #[error("not outerplanar: the barycentric order is not a Hamiltonian cycle (at vertex {vertex})")]
    NotAHamiltonianCycle {
        /// The vertex where the order fails.
        vertex: u32,
    },
    /// The fixed vertices `s`, `t` are out of range, equal, or not adjacent.
    #[error("the fixed vertices {s} and {t} must be two adjacent vertices of the {vertices}-vertex graph")]
    BadStart {
        /// The vertex fixed at 0.
        s: u32,
        /// The vertex fixed at 1.
        t: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// Per-entry weights of the wrong length.
    #[error("{found} weights given, the graph has {expected} CSR entries")]
    WeightCount {
        /// `graph.targets.len()`.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A weight is not positive and finite.
    #[error("weight of edge {from} -> {to} is {weight}; weights must be positive and finite")]
    BadWeight {
        /// Row vertex.
        from: u32,
        /// Neighbour.
        to: u32,
        /// The weight.
        weight: f64,
    },
}

/// Weights of the convex combinations: uniform, or one positive weight per CSR entry (aligned
/// with `graph.targets`: the weight of neighbour `targets[o]` in the row of its vertex); rows are
/// normalised, and the weights need not be symmetric.
#[derive(Clone, Copy, Debug, Default)]
pub enum Weights<'a> {
    /// `w_vu = 1 / deg(v)` (Tutte).
    #[default]
    Uniform,
    /// Given positive weights per CSR entry.
    PerEntry(&'a [f64]),
}

/// One elimination step, kept for the back substitution: `x_v = (rhs + Σ c x_u) / diag`.
struct Eliminated {
    vertex: u32,
    diag: f64,
    rhs: f64,
    row: Vec<(u32, f64)>,
}

/// The one-dimensional barycentric map with `φ(s) = 0`, `φ(t) = 1` (`s`, `t` adjacent), or an
/// error if the elimination gets stuck (see the module docs).
///
/// # Errors
/// [`OuterplanarError::BadStart`] unless `s` and `t` are distinct adjacent vertices,
/// [`OuterplanarError::WeightCount`] for per-entry weights of the wrong length,
/// [`OuterplanarError::NotOuterplanar`], [`OuterplanarError::BadWeight`].
pub fn barycentric_map(graph: &CsrGraph, s: u32, t: u32, weights: Weights) -> Result<Vec<f64>, OuterplanarError> {
    let n = graph.len();
    if s as usize >= n || t as usize >= n || graph.neighbours(s as usize).binary_search(&t).is_err() {
        return Err(OuterplanarError::BadStart { s, t, vertices: n });
    }
    if let Weights::PerEntry(ws) = weights {
        if ws.len() != graph.targets.len() {
            return Err(OuterplanarError::WeightCount { expected: graph.targets.len(), found: ws.len() });
        }
    }
    // Row v: d_v x_v − Σ_u c_vu x_u = r_v over the unknown vertices; the fixed ones are in r.
    let fixed = |v: u32| v == s || v == t;
    let value = |v: u32| if v == t { 1.0 } else { 0.0 };
    let mut rows: Vec<BTreeMap<u32, f64>> = vec![BTreeMap::new(); n];
    let mut diag = vec![0.0f64; n];
    let mut rhs = vec![0.0f64; n];
    for v in 0..n as u32 {
        if fixed(v) {
            continue;
        }
        let (start, end) = (graph.offsets[v as usize], graph.offsets[v as usize + 1]);
        let mut total = 0.0;
        for o in start..end {
            let w = match weights {
                Weights::Uniform => 1.0,
                Weights::PerEntry(ws) => ws[o],
            };
            if !(w.is_finite() && w > 0.0) {
                return Err(OuterplanarError::BadWeight { from: v, to: graph.targets[o], weight: w });
            }
            total += w;
        }
        diag[v as usize] = 1.0;
        for o in start..end {
            let u = graph.targets[o];
            let w = match weights {
                Weights::Uniform => 1.0,
                Weights::PerEntry(ws) => ws[o],
            } / total;
            if fixed(u) {
                rhs[v as usize] += w * value(u);
            } else {
                rows[v as usize].insert(u, w);
            }
        }
    }
    // Elimination in degree-≤2 order (the pattern is symmetric: u in row v iff v in row u).
    let mut eliminated = vec![false; n];
    let mut queued = vec![false; n];
    let mut queue: std::collections::VecDeque<u32> = std::collections::VecDeque::new();
    for v in 0..n as u32 {
        if !fixed(v) && rows[v as usize].len() <= 2 {
            queue.push_back(v);
            queued[v as usize] = true;
        }
    }
    let mut order: Vec<Eliminated> = Vec::new();
    let unknowns = (0..n as u32).filter(|&v| !fixed(v)).count();
    while let Some(v) = queue.pop_front() {
        let vi = v as usize;
        let row: Vec<(u32, f64)> = rows[vi].iter().map(|(&u, &c)| (u, c)).collect();
        let (d, r) = (diag[vi], rhs[vi]);
        eliminated[vi] = true;
        rows[vi].clear();
        for &(u, _) in &row {
            let ui = u as usize;
            let c_uv = rows[ui].remove(&v).unwrap_or(0.0);
            let f = c_uv / d;
            rhs[ui] += f * r;
            for &(k, c_vk) in &row {
                if k == u {
                    diag[ui] -= f * c_vk;
                } else {
                    *rows[ui].entry(k).or_insert(0.0) += f * c_vk;
                }
            }
            if !queued[ui] && rows[ui].len() <= 2 {
                queued[ui] = true;
                queue.push_back(u);
            }
        }
        order.push(Eliminated { vertex: v, diag: d, rhs: r, row });
    }
    if order.len() < unknowns {
        let vertex = (0..n as u32).find(|&v| !fixed(v) && !eliminated[v as usize]).unwrap_or(0);
        return Err(OuterplanarError::NotOuterplanar { vertex });
    }
    let mut phi = vec![0.0f64; n];
    phi[t as usize] = 1.0;
    for e in order.iter().rev() {
        phi[e.vertex as usize] = (e.rhs + e.row.iter().map(|&(u, c)| c * phi[u as usize]).sum::<f64>()) / e.diag;
    }
    Ok(phi)
}

/// The Hamiltonian cycle of a biconnected outerplanar graph (Algorithm 1, see the module docs):
/// the order `s, …, t` by `φ`, for `s` the smallest vertex of degree 2 and `t` its larger
/// neighbour (the cycle closes with the edge `t s`).
///
/// # Errors
/// [`OuterplanarError`] naming why the graph has no such cycle.
///
/// # Example
/// ```
/// use pointweave::graph::{hamiltonian_cycle, CsrGraph, Weights};
/// // A hexagon with two non-crossing chords.
/// let g = CsrGraph::from_edges(6, &[[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 2], [3, 5]]).unwrap();
/// let cycle = hamiltonian_cycle(&g, Weights::Uniform).unwrap();
/// assert_eq!(cycle, vec![1, 0, 5, 4, 3, 2]);
/// ```
pub fn hamiltonian_cycle(graph: &CsrGraph, weights: Weights) -> Result<Vec<u32>, OuterplanarError> {
    let n = graph.len();
    if n < 3 {
        return Err(OuterplanarError::TooSmall { vertices: n });
    }
    if let Some(v) = (0..n).find(|&v| graph.degree(v) < 2) {
        return Err(OuterplanarError::NotBiconnected { vertex: v as u32 });
    }
    let s = (0..n).find(|&v| graph.degree(v) == 2).ok_or(OuterplanarError::NoDegreeTwoVertex)? as u32;
    let t = graph.neighbours(s as usize)[1];
    let phi = barycentric_map(graph, s, t, weights)?;
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&a, &b| phi[a as usize].total_cmp(&phi[b as usize]).then(a.cmp(&b)));
    for w in order.windows(2) {
        let (a, b) = (w[0], w[1]);
        if graph.neighbours(a as usize).binary_search(&b).is_err() {
            return Err(OuterplanarError::NotAHamiltonianCycle { vertex: a });
        }
    }
    Ok(order)
}

/// The outcome of [`test_outerplanar`].
#[derive(Clone, Debug, PartialEq)]
pub struct OuterplanarTest {
    /// Whether the graph is outerplanar.
    pub outerplanar: bool,
    /// For an outerplanar graph: the Hamiltonian cycle (outer face) of every block with at least
    /// three vertices, in block order ([`biconnected_components`]); bridges need none.
    pub cycles: Vec<Vec<u32>>,
    /// For a non-outerplanar graph: why (the first block that failed).
    pub reason: Option<String>,
}

/// Whether `graph` is outerplanar (Algorithm 2, see the module docs), block by block.
///
/// # Example
/// ```
/// use pointweave::graph::{test_outerplanar, CsrGraph};
/// let k4 = CsrGraph::from_edges(4, &[[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]).unwrap();
/// assert!(!test_outerplanar(&k4).outerplanar);
/// let square = CsrGraph::from_edges(4, &[[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]]).unwrap();
/// assert!(test_outerplanar(&square).outerplanar);
/// ```
pub fn test_outerplanar(graph: &CsrGraph) -> OuterplanarTest {
    let blocks = biconnected_components(graph);
    let mut cycles = Vec::new();
    for (edges, vertices) in blocks.edges.iter().zip(&blocks.vertices) {
        if edges.len() == 1 {
            continue;
        }
        let m = vertices.len();
        let fail = |why: String| OuterplanarTest { outerplanar: false, cycles: Vec::new(), reason: Some(why) };
        if edges.len() > 2 * m - 3 {
            return fail(format!("a block on {m} vertices has {} edges (more than 2n - 3)", edges.len()));
        }
        // The block as a graph on 0..m.
        let local = |v: u32| vertices.binary_search(&v).map(|x| x as u32).unwrap_or(u32::MAX);
        let local_edges: Vec<[u32; 2]> = edges.iter().map(|e| [local(e[0]), local(e[1])]).collect();
        let Ok(g) = CsrGraph::from_edges(m, &local_edges) else {
            return fail("internal: block relabelling failed".into());
        };
        let cycle = match hamiltonian_cycle(&g, Weights::Uniform) {
            Ok(c) => c,
            Err(e) => return fail(format!("block containing vertex {}: {e}", vertices[0])),
        };
        if let Some(e) = crossing_chord(&g, &cycle) {
            return fail(format!(
                "block containing vertex {}: chords {}-{} and {}-{} cross",
                vertices[0],
                vertices[e[0][0] as usize],
                vertices[e[0][1] as usize],
                vertices[e[1][0] as usize],
                vertices[e[1][1] as usize]
            ));
        }
        cycles.push(cycle.iter().map(|&v| vertices[v as usize]).collect());
    }
    OuterplanarTest { outerplanar: true, cycles, reason: None }
}

/// Two chords of `g` that cross with respect to the cyclic order `cycle`, if any (stack sweep:
/// chords as parenthesis pairs over the positions).
fn crossing_chord(g: &CsrGraph, cycle: &[u32]) -> Option<[[u32; 2]; 2]> {
    let m = cycle.len();
    let mut pos = vec![0usize; m];
    for (i, &v) in cycle.iter().enumerate() {
        pos[v as usize] = i;
    }
    // Chords by position: (a, b) with a < b, not consecutive on the cycle.
    let mut opening: Vec<Vec<usize>> = vec![Vec::new(); m];
    for e in g.edges() {
        let (a, b) = (pos[e[0] as usize].min(pos[e[1] as usize]), pos[e[0] as usize].max(pos[e[1] as usize]));
        if b - a == 1 || (a == 0 && b == m - 1) {
            continue;
        }
        opening[a].push(b);
    }
    // Sweep the positions: at a, push its chords' far ends, largest first (nested ones last);
    // at b, the top of the stack must close at b.
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for a in 0..m {
        while let Some(&(start, end)) = stack.last() {
            // A chord above another is nested in it, so no chord on the stack ends before `a`.
            debug_assert!(end >= a, "chord {start}-{end} still open at {a}");
            if end == a {
                stack.pop();
            } else {
                break;
            }
        }
        let mut ends = std::mem::take(&mut opening[a]);
        ends.sort_unstable_by(|x, y| y.cmp(x));
        for b in ends {
            if let Some(&(s2, e2)) = stack.last() {
                if b > e2 {
                    return Some([[cycle[a], cycle[b]], [cycle[s2], cycle[e2]]]);
                }
            }
            stack.push((a, b));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointweave_testkit::graphs::{random_edges, random_outerplanar};
    use pointweave_testkit::Rng;

    /// Whether two cyclic orders are the same up to rotation and reversal.
    fn same_cycle(a: &[u32], b: &[u32]) -> bool {
        let n = a.len();
        if n != b.len() {
            return false;
        }
        let Some(start) = b.iter().position(|&x| x == a[0]) else { return false };
        let forward = (0..n).all(|i| a[i] == b[(start + i) % n]);
        let backward = (0..n).all(|i| a[i] == b[(start + n - i) % n]);
        forward || backward
    }

    #[test]
    fn recovers_the_cycle_of_random_outerplanar_graphs_from_every_start() {
        let mut rng = Rng::new(17);
        for case in 0..3000 {
            let n = 3 + (rng.uniform() * 40.0) as usize;
            let (edges, cycle) = random_outerplanar(&mut rng, n, 0.4);
            let g = CsrGraph::from_edges(n, &edges).unwrap();
            let random: Vec<f64> = (0..g.targets.len()).map(|_| 0.05 + rng.uniform()).collect();
            let weights = if case % 2 == 0 { Weights::Uniform } else { Weights::PerEntry(&random) };
            let got = hamiltonian_cycle(&g, weights).unwrap_or_else(|e| panic!("case {case}: {e}"));
            assert!(same_cycle(&got, &cycle), "case {case}: {got:?} vs {cycle:?}");
            // Every degree-2 start and either neighbour gives the same cycle.
            for s in (0..n as u32).filter(|&v| g.degree(v as usize) == 2).take(4) {
                for &t in g.neighbours(s as usize) {
                    let phi = barycentric_map(&g, s, t, weights).unwrap();
                    let mut order: Vec<u32> = (0..n as u32).collect();
                    order.sort_by(|&a, &b| phi[a as usize].total_cmp(&phi[b as usize]));
                    assert!(same_cycle(&order, &cycle), "case {case}, start {s}-{t}");
                }
            }
            assert!(test_outerplanar(&g).outerplanar, "case {case}");
        }
    }

    /// Reference for small graphs: outerplanar iff some cyclic order of the vertices has no two
    /// crossing edges (vertices on a circle, edges straight).
    fn brute_outerplanar(n: usize, edges: &[[u32; 2]]) -> bool {
        fn permutations(rest: &mut Vec<u32>, current: &mut Vec<u32>, f: &mut dyn FnMut(&[u32]) -> bool) -> bool {
            if rest.is_empty() {
                return f(current);
            }
            for i in 0..rest.len() {
                let v = rest.remove(i);
                current.push(v);
                let found = permutations(rest, current, f);
                current.pop();
                rest.insert(i, v);
                if found {
                    return true;
                }
            }
            false
        }
        if n <= 3 {
            return true;
        }
        let mut rest: Vec<u32> = (1..n as u32).collect();
        let mut current = vec![0u32];
        permutations(&mut rest, &mut current, &mut |order| {
            let mut pos = vec![0usize; n];
            for (i, &v) in order.iter().enumerate() {
                pos[v as usize] = i;
            }
            let chords: Vec<(usize, usize)> = edges
                .iter()
                .map(|e| (pos[e[0] as usize].min(pos[e[1] as usize]), pos[e[0] as usize].max(pos[e[1] as usize])))
                .collect();
            !chords.iter().any(|&(a, b)| chords.iter().any(|&(c, d)| a < c && c < b && b < d))
        })
    }

    #[test]
    fn agrees_with_a_brute_force_reference_on_random_small_graphs() {
        let mut rng = Rng::new(23);
        let mut counts = [0usize; 2];
        for case in 0..1500 {
            let n = 1 + (rng.uniform() * 7.0) as usize;
            let edges = random_edges(&mut rng, n, [0.3, 0.5, 0.7][case % 3]);
            let g = CsrGraph::from_edges(n, &edges).unwrap();
            let expected = brute_outerplanar(n, &edges);
            let got = test_outerplanar(&g);
            assert_eq!(got.outerplanar, expected, "case {case}: {edges:?} ({:?})", got.reason);
            counts[usize::from(expected)] += 1;
        }
        // Both outcomes were exercised.
        assert!(counts[0] > 100 && counts[1] > 100, "{counts:?}");
    }

    #[test]
    fn rejects_k4_k23_and_crossing_chords() {
        let k4 = CsrGraph::from_edges(4, &[[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]).unwrap();
        assert!(!test_outerplanar(&k4).outerplanar);
        let k23 = CsrGraph::from_edges(5, &[[0, 2], [0, 3], [0, 4], [1, 2], [1, 3], [1, 4]]).unwrap();
        assert!(!test_outerplanar(&k23).outerplanar);
        assert!(hamiltonian_cycle(&k4, Weights::Uniform).is_err());
        let triangle = CsrGraph::from_edges(3, &[[0, 1], [1, 2], [2, 0]]).unwrap();
        assert_eq!(test_outerplanar(&triangle).cycles, vec![vec![0, 1, 2]]);
        let mut rng = Rng::new(29);
        for case in 0..500 {
            let n = 6 + (rng.uniform() * 30.0) as usize;
            let (mut edges, cycle) = random_outerplanar(&mut rng, n, 0.6);
            // An extra chord crossing an existing one: pick a chord (a, b) by position and join
            // a vertex strictly inside to one strictly outside.
            let mut pos = vec![0usize; n];
            for (i, &v) in cycle.iter().enumerate() {
                pos[v as usize] = i;
            }
            let chord = edges
                .iter()
                .map(|e| (pos[e[0] as usize].min(pos[e[1] as usize]), pos[e[0] as usize].max(pos[e[1] as usize])))
                .find(|&(a, b)| b - a >= 2 && !(a == 0 && b == n - 1));
            let Some((a, b)) = chord else { continue };
            let inside = cycle[a + 1];
            let outside = cycle[(b + 1) % n];
            if (b + 1) % n == a {
                continue;
            }
            edges.push([inside, outside]);
            let g = CsrGraph::from_edges(n, &edges).unwrap();
            assert!(!test_outerplanar(&g).outerplanar, "case {case}");
        }
    }

    #[test]
    fn blocks_are_handled_one_by_one_and_errors_are_named() {
        // Two squares sharing vertex 3, plus a pendant edge: outerplanar, two cycles.
        let g =
            CsrGraph::from_edges(8, &[[0, 1], [1, 2], [2, 3], [3, 0], [3, 4], [4, 5], [5, 6], [6, 3], [6, 7]]).unwrap();
        let t = test_outerplanar(&g);
        assert!(t.outerplanar);
        assert_eq!(t.cycles.len(), 2);
        assert!(matches!(hamiltonian_cycle(&g, Weights::Uniform), Err(OuterplanarError::NotBiconnected { vertex: 7 })));
        let tiny = CsrGraph::from_edges(2, &[[0, 1]]).unwrap();
        assert!(matches!(hamiltonian_cycle(&tiny, Weights::Uniform), Err(OuterplanarError::TooSmall { vertices: 2 })));
        let square = CsrGraph::from_edges(4, &[[0, 1], [1, 2], [2, 3], [3, 0]]).unwrap();
        // Vertex 0 is fixed (the start), so its row is not read; vertex 1 is unknown.
        let bad = [1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        assert!(matches!(hamiltonian_cycle(&square, Weights::PerEntry(&bad)), Err(OuterplanarError::BadWeight { .. })));
        assert!(matches!(
            hamiltonian_cycle(&square, Weights::PerEntry(&bad[..3])),
            Err(OuterplanarError::WeightCount { expected: 8, found: 3 })
        ));
        for (s, t) in [(0, 2), (0, 0), (0, 9), (9, 0)] {
            assert!(
                matches!(barycentric_map(&square, s, t, Weights::Uniform), Err(OuterplanarError::BadStart { .. })),
                "{s}-{t}"
            );
        }
    }
}
