//! Single-source shortest paths with Euclidean edge lengths (Dijkstra), and the farthest vertex:
//! the step of the double sweep that finds the ends of a longest shortest path (curve ends,
//! chain ends of boundary loops).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::CsrGraph;
use crate::types::Point3;

/// A heap entry: (distance, vertex), popped smallest distance first, then smallest vertex.
#[derive(PartialEq)]
struct Item(f64, u32);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Item {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// The graph distance from `source` to every vertex (edge length: the Euclidean distance of its
/// endpoints in `points`; unreached vertices: infinity), and the reached vertex farthest from it
/// (ties: smallest index).
///
/// # Panics
/// If `source` or an edge endpoint is not a point index (a caller bug).
pub fn farthest_vertex(graph: &CsrGraph, points: &[Point3], source: u32) -> (u32, Vec<f64>) {
    let mut dist = vec![f64::INFINITY; graph.len()];
    let mut heap = BinaryHeap::new();
    dist[source as usize] = 0.0;
    heap.push(Item(0.0, source));
    while let Some(Item(d, v)) = heap.pop() {
        if d > dist[v as usize] {
            continue;
        }
        for &w in graph.neighbours(v as usize) {
            let nd = d + (points[v as usize] - points[w as usize]).length();
            if nd < dist[w as usize] {
                dist[w as usize] = nd;
                heap.push(Item(nd, w));
            }
        }
    }
    let far = (0..graph.len() as u32)
        .filter(|&v| dist[v as usize].is_finite())
        .max_by(|&a, &b| dist[a as usize].total_cmp(&dist[b as usize]).then(b.cmp(&a)))
        .unwrap_or(source);
    (far, dist)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn farthest_on_a_path_and_unreached_vertices() {
        let p: Vec<Point3> = (0..5).map(|i| Point3::new(f64::from(i * i), 0.0, 0.0)).collect();
        let g = CsrGraph::from_edges(5, &[[0, 1], [1, 2], [2, 3]]).unwrap();
        let (far, dist) = farthest_vertex(&g, &p, 1);
        assert_eq!(far, 3);
        assert_eq!(dist[..4], [1.0, 0.0, 3.0, 8.0]);
        assert!(dist[4].is_infinite());
    }
}
