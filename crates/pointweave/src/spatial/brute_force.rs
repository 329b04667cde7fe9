//! Brute-force queries: the O(n) per query oracle every other index is tested against.

use super::{check_points, Neighbour, SpatialError, SpatialIndex};
use crate::types::Point3;

/// Answers every query by scanning all points. Use it as a test oracle or for tiny clouds.
#[derive(Clone, Debug)]
pub struct BruteForce<'a> {
    points: &'a [Point3],
}

impl<'a> BruteForce<'a> {
    /// Wraps `points` (no copy).
    ///
    /// # Errors
    /// See [`check_points`].
    pub fn new(points: &'a [Point3]) -> Result<Self, SpatialError> {
        check_points(points)?;
        Ok(Self { points })
    }
}

impl SpatialIndex for BruteForce<'_> {
    fn points(&self) -> &[Point3] {
        self.points
    }

    fn knn(&self, query: Point3, k: usize, max_distance: f64, exclude: Option<u32>, out: &mut Vec<Neighbour>) {
        let max2 = max_distance * max_distance;
        self.ball_sq(query, max2, exclude, out);
        out.truncate(k);
    }

    fn ball(&self, query: Point3, radius: f64, exclude: Option<u32>, out: &mut Vec<Neighbour>) {
        self.ball_sq(query, radius * radius, exclude, out);
    }
}

impl BruteForce<'_> {
    fn ball_sq(&self, query: Point3, max2: f64, exclude: Option<u32>, out: &mut Vec<Neighbour>) {
        out.clear();
        for (i, p) in self.points.iter().enumerate() {
            let index = i as u32;
            if Some(index) == exclude {
                continue;
            }
            let distance_squared = (*p - query).length_squared();
            if distance_squared <= max2 {
                out.push(Neighbour { index, distance_squared });
            }
        }
        out.sort_unstable_by(Neighbour::cmp_key);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knn_sorts_by_distance_then_index_and_excludes_self() {
        let pts = [Point3::ZERO, Point3::X, Point3::NEG_X, Point3::X, Point3::new(3.0, 0.0, 0.0)];
        let bf = BruteForce::new(&pts).unwrap();
        let mut out = Vec::new();
        bf.knn(Point3::ZERO, 3, f64::INFINITY, Some(0), &mut out);
        let idx: Vec<u32> = out.iter().map(|n| n.index).collect();
        assert_eq!(idx, vec![1, 2, 3]);
        bf.ball(Point3::ZERO, 1.0, None, &mut out);
        assert_eq!(out.len(), 4);
        assert!(BruteForce::new(&[Point3::new(f64::NAN, 0.0, 0.0)]).is_err());
    }
}
