//! Random graphs for graph-algorithm tests: `G(n, p)` edge lists and random outerplanar graphs.

use crate::Rng;

/// The edges `[a, b]` (`a < b`) of a `G(n, p)` random graph: each pair independently with
/// probability `p`, pairs in lexicographic order.
pub fn random_edges(rng: &mut Rng, n: usize, p: f64) -> Vec<[u32; 2]> {
    let mut edges = Vec::new();
    for a in 0..n as u32 {
        for b in a + 1..n as u32 {
            if rng.uniform() < p {
                edges.push([a, b]);
            }
        }
    }
    edges
}

/// A random biconnected outerplanar graph on `n ≥ 3` vertices: a polygon, triangulated by random
/// recursive splits, with each chord then deleted with probability `delete`, and the vertices
/// randomly relabelled. Returns the edges and the Hamiltonian cycle (the polygon, relabelled).
pub fn random_outerplanar(rng: &mut Rng, n: usize, delete: f64) -> (Vec<[u32; 2]>, Vec<u32>) {
    assert!(n >= 3, "random_outerplanar: need n >= 3, got {n}");
    let mut edges: Vec<[u32; 2]> = (0..n as u32).map(|i| [i, (i + 1) % n as u32]).collect();
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j - i < 2 {
            continue;
        }
        let k = i + 1 + ((rng.uniform() * (j - i - 1) as f64) as usize).min(j - i - 2);
        for (a, b) in [(i, k), (k, j)] {
            if b - a >= 2 && rng.uniform() >= delete {
                edges.push([a as u32, b as u32]);
            }
            stack.push((a, b));
        }
    }
    let mut label: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        let j = ((rng.uniform() * (i + 1) as f64) as usize).min(i);
        label.swap(i, j);
    }
    let edges = edges.iter().map(|e| [label[e[0] as usize], label[e[1] as usize]]).collect();
    (edges, label)
}
