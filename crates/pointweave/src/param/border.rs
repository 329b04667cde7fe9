//! Border maps: positions in the plane for a closed boundary loop (ALGORITHMS.md §3.6.1).
//!
//! The loop `p_0 … p_{m−1}` (closing back to `p_0`) gets a parameter `t_k ∈ [0, 1)` from the
//! cumulative edge measure, `t_0 = 0`:
//! uniform (every edge 1), chord length (`|p_{k+1} − p_k|`, the GoTools default) or centripetal
//! (`|p_{k+1} − p_k|^½`). The circle places `p_k` at `(cos 2πt_k, sin 2πt_k)`, counter-clockwise:
//! a strictly convex border, so no dividing edge can be mapped into a straight side (Floater 2003).
//! The square `[0, 1]²` takes as corners the four vertices whose parameters are nearest to
//! `0, ¼, ½, ¾` (distinct, in loop order) and spaces each side's vertices by the same measure, so
//! the border polygon is exactly the square; a dividing edge with both ends on one side then
//! folds the map (the convex-combination stage counts flipped triangles).

use std::f64::consts::TAU;

use crate::types::Point3;

/// The shape of the parameter domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BorderShape {
    /// The unit circle (strictly convex).
    Circle,
    /// The unit square `[0, 1]²`, corners at the loop's quarter points.
    Square,
}

/// How the boundary vertices are spaced along the border.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Spacing {
    /// Equal steps.
    Uniform,
    /// Steps proportional to the 3D edge lengths.
    ChordLength,
    /// Steps proportional to the square roots of the edge lengths.
    Centripetal,
}

/// Why a border map could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BorderError {
    /// Fewer than 3 boundary vertices (4 for the square).
    #[error("a {shape:?} border needs at least {needed} boundary vertices, got {found}")]
    TooFewVertices {
        /// The requested shape.
        shape: BorderShape,
        /// Minimum.
        needed: usize,
        /// Found.
        found: usize,
    },
    /// A loop index past the point list.
    #[error("boundary loop entry {position} is point {point}, but there are only {points} points")]
    OutOfRange {
        /// Position in the loop.
        position: usize,
        /// The bad index.
        point: u32,
        /// Number of points.
        points: usize,
    },
    /// A loop point has a NaN or infinite coordinate.
    #[error("boundary point {point} has a non-finite coordinate")]
    NonFinite {
        /// The point.
        point: u32,
    },
    /// The loop's edges all have zero measure (coincident points).
    #[error("the boundary loop has zero length")]
    ZeroLength,
}

/// The parameter `t_k ∈ [0, 1)` of each loop vertex (module docs).
fn parameters(points: &[Point3], boundary: &[u32], spacing: Spacing) -> Result<Vec<f64>, BorderError> {
    let m = boundary.len();
    let step = |k: usize| {
        let d = points[boundary[k] as usize].distance(points[boundary[(k + 1) % m] as usize]);
        match spacing {
            Spacing::Uniform => 1.0,
            Spacing::ChordLength => d,
            Spacing::Centripetal => d.sqrt(),
        }
    };
    let steps: Vec<f64> = (0..m).map(step).collect();
    let total: f64 = steps.iter().sum();
    if total <= 0.0 || !total.is_finite() {
        return Err(BorderError::ZeroLength);
    }
    let mut t = Vec::with_capacity(m);
    let mut acc = 0.0;
    for s in &steps {
        t.push(acc / total);
        acc += s;
    }
    Ok(t)
}

/// Plane positions for the closed loop `boundary` (indices into `points`), counter-clockwise
/// (module docs).
///
/// # Errors
/// [`BorderError`] for too short a loop, bad indices, non-finite points or a loop of zero length.
pub fn border_positions(
    points: &[Point3],
    boundary: &[u32],
    shape: BorderShape,
    spacing: Spacing,
) -> Result<Vec<[f64; 2]>, BorderError> {
    let m = boundary.len();
    let needed = if shape == BorderShape::Square { 4 } else { 3 };
    if m < needed {
        return Err(BorderError::TooFewVertices { shape, needed, found: m });
    }
    if let Some((position, &point)) = boundary.iter().enumerate().find(|(_, &p)| p as usize >= points.len()) {
        return Err(BorderError::OutOfRange { position, point, points: points.len() });
    }
    if let Some(&point) = boundary.iter().find(|&&p| !points[p as usize].is_finite()) {
        return Err(BorderError::NonFinite { point });
    }
    let t = parameters(points, boundary, spacing)?;
    Ok(match shape {
        BorderShape::Circle => t.iter().map(|&t| [(TAU * t).cos(), (TAU * t).sin()]).collect(),
        BorderShape::Square => square(&t),
    })
}

/// Square positions: corners at the vertices nearest the quarter parameters, sides spaced by `t`.
fn square(t: &[f64]) -> Vec<[f64; 2]> {
    let m = t.len();
    let mut corners = [0usize; 4];
    for q in 1..4 {
        let target = q as f64 / 4.0;
        // Nearest to the quarter point, strictly after the previous corner and leaving room for
        // the remaining corners.
        let lo = corners[q - 1] + 1;
        let hi = m - (4 - q);
        corners[q] = (lo..=hi).min_by(|&a, &b| (t[a] - target).abs().total_cmp(&(t[b] - target).abs())).unwrap_or(lo);
    }
    // Corner q of the square, counter-clockwise from (0, 0).
    let corner = |q: usize| match q % 4 {
        0 => [0.0, 0.0],
        1 => [1.0, 0.0],
        2 => [1.0, 1.0],
        _ => [0.0, 1.0],
    };
    let mut out = vec![[0.0; 2]; m];
    for q in 0..4 {
        let (start, end) = (corners[q], if q == 3 { m } else { corners[q + 1] });
        let (t0, t1) = (t[start], if q == 3 { 1.0 } else { t[end] });
        let (a, b) = (corner(q), corner(q + 1));
        for k in start..end {
            let s = if t1 > t0 { (t[k] - t0) / (t1 - t0) } else { 0.0 };
            out[k] = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn polygon(m: usize, jitter: f64) -> Vec<Point3> {
        (0..m)
            .map(|k| {
                let a = TAU * (k as f64 + jitter * ((k * 7 % 5) as f64 / 5.0 - 0.4)) / m as f64;
                Point3::new(a.cos() * 2.0, a.sin(), 0.3 * (3.0 * a).sin())
            })
            .collect()
    }

    #[test]
    fn circle_positions_follow_the_spacing() {
        let p = polygon(40, 0.8);
        let loop_: Vec<u32> = (0..40).collect();
        for spacing in [Spacing::Uniform, Spacing::ChordLength, Spacing::Centripetal] {
            let u = border_positions(&p, &loop_, BorderShape::Circle, spacing).unwrap();
            assert_eq!(u[0], [1.0, 0.0]);
            // On the circle, counter-clockwise, in order.
            let mut last = -1.0;
            for q in &u {
                assert!((q[0].hypot(q[1]) - 1.0).abs() < 1e-15);
                let a = q[1].atan2(q[0]).rem_euclid(TAU);
                assert!(a > last, "{spacing:?}");
                last = a;
            }
        }
        // Chord length: arc steps proportional to the edge lengths.
        let u = border_positions(&p, &loop_, BorderShape::Circle, Spacing::ChordLength).unwrap();
        let total: f64 = (0..40).map(|k| p[k].distance(p[(k + 1) % 40])).sum();
        for k in 0..39 {
            let arc = (u[k + 1][1].atan2(u[k + 1][0]) - u[k][1].atan2(u[k][0])).rem_euclid(TAU);
            assert!((arc - TAU * p[k].distance(p[k + 1]) / total).abs() < 1e-12);
        }
    }

    #[test]
    fn square_corners_are_loop_vertices_and_sides_are_straight() {
        let p = polygon(37, 0.5);
        let loop_: Vec<u32> = (0..37).collect();
        let u = border_positions(&p, &loop_, BorderShape::Square, Spacing::ChordLength).unwrap();
        let corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        for c in corners {
            assert_eq!(u.iter().filter(|&&q| q == c).count(), 1, "corner {c:?}");
        }
        assert!(u.iter().all(|q| q[0] == 0.0 || q[0] == 1.0 || q[1] == 0.0 || q[1] == 1.0));
        // The smallest loop works, too short ones are refused.
        let four = border_positions(&p, &[0, 9, 18, 27], BorderShape::Square, Spacing::Uniform).unwrap();
        assert_eq!(four, corners.to_vec());
        assert!(matches!(
            border_positions(&p, &[0, 9, 18], BorderShape::Square, Spacing::Uniform),
            Err(BorderError::TooFewVertices { needed: 4, found: 3, .. })
        ));
        assert!(matches!(
            border_positions(&p, &[0, 1, 99], BorderShape::Circle, Spacing::Uniform),
            Err(BorderError::OutOfRange { position: 2, point: 99, .. })
        ));
        let mut nan = p.clone();
        nan[1].x = f64::NAN;
        assert_eq!(
            border_positions(&nan, &[0, 1, 2], BorderShape::Circle, Spacing::ChordLength),
            Err(BorderError::NonFinite { point: 1 })
        );
        let same = vec![Point3::ONE; 5];
        assert_eq!(
            border_positions(&same, &[0, 1, 2], BorderShape::Circle, Spacing::ChordLength),
            Err(BorderError::ZeroLength)
        );
    }
}
