//! Single-source shortest paths with Euclidean edge lengths (Dijkstra), and the farthest vertex:
//! the step of the double sweep that finds the ends of a longest shortest path (curve ends,
//! chain ends of boundary loops), and the path between those ends.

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
    let (far, dist, _) = sweep(graph, points, source);
    (far, dist)
}

/// Dijkstra from `source`: the farthest reached vertex, the distances and each reached vertex's
/// predecessor on its shortest path (`u32::MAX` for the source and unreached vertices).
fn sweep(graph: &CsrGraph, points: &[Point3], source: u32) -> (u32, Vec<f64>, Vec<u32>) {
    let mut dist = vec![f64::INFINITY; graph.len()];
    let mut pred = vec![u32::MAX; graph.len()];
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
                pred[w as usize] = v;
                heap.push(Item(nd, w));
            }
        }
    }
    let far = (0..graph.len() as u32)
        .filter(|&v| dist[v as usize].is_finite())
        .max_by(|&a, &b| dist[a as usize].total_cmp(&dist[b as usize]).then(b.cmp(&a)))
        .unwrap_or(source);
    (far, dist, pred)
}

/// A longest shortest path of the component of `start` by the double sweep: `a` farthest from
/// `start`, `z` farthest from `a`, and the vertices of a shortest path from `a` to `z`, in order
/// (a single vertex when the component has no edge). On a tree this is the exact diameter path
/// (the chains of boundary points of `boundary::loops`). Coincident points (zero-length edges)
/// are fine: the path follows the predecessors Dijkstra recorded.
///
/// # Panics
/// As [`farthest_vertex`].
pub fn double_sweep_path(graph: &CsrGraph, points: &[Point3], start: u32) -> Vec<u32> {
    let (a, _) = farthest_vertex(graph, points, start);
    let (z, _, pred) = sweep(graph, points, a);
    let mut path = vec![z];
    let mut v = z;
    while v != a {
        v = pred[v as usize];
        path.push(v);
    }
    path.reverse();
    path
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

    #[test]
    fn double_sweep_path_is_the_diameter_of_a_tree() {
        // A path 0-1-2-3-4 with a short branch 2-5: the diameter is the path, end to end.
        let p: Vec<Point3> = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (4.0, 0.0), (2.0, 0.5)]
            .iter()
            .map(|&(x, y)| Point3::new(x, y, 0.0))
            .collect();
        let g = CsrGraph::from_edges(6, &[[0, 1], [1, 2], [2, 3], [3, 4], [2, 5]]).unwrap();
        let path = double_sweep_path(&g, &p, 5);
        assert!(path == [0, 1, 2, 3, 4] || path == [4, 3, 2, 1, 0], "{path:?}");
        let lonely = CsrGraph::from_edges(2, &[]).unwrap();
        assert_eq!(double_sweep_path(&lonely, &p[..2], 1), vec![1]);
    }

    #[test]
    fn double_sweep_path_through_coincident_points() {
        // 0-1-2-3 with points 1 and 2 at the same place (a fuzz finding: the predecessor search
        // by strictly smaller distance found none across the zero-length edge).
        let p: Vec<Point3> = [0.0, 1.0, 1.0, 2.0].iter().map(|&x| Point3::new(x, 0.0, 0.0)).collect();
        let g = CsrGraph::from_edges(4, &[[0, 1], [1, 2], [2, 3]]).unwrap();
        let path = double_sweep_path(&g, &p, 1);
        assert!(path == vec![0, 1, 2, 3] || path == vec![3, 2, 1, 0], "{path:?}");
    }
}
