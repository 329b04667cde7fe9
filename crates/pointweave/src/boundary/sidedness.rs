//! The last check of an extracted loop (ours): a boundary has the surface on **one side**.
//!
//! The opening-angle test works in a tangent plane, and two kinds of place fool it where no
//! boundary is: thin parts and sharp ridges, where the surface folds back within one
//! neighbourhood (a horn's tip, a knife edge, the crease of a CAD part at 60°) and the
//! projection lays both sides of the fold onto one half-plane; and coarse, uneven parts, where
//! the detected points run across the surface. Either way, the loop the graph stages build
//! through such points is not a boundary curve, and in 3D it shows:
//!
//! * **Two-sided vertices**: at a loop vertex `v` with loop neighbours `u`, `w`, tangent
//!   `t = (w − u)/|w − u|` and normal `n`, the plane spanned by `t` and `n` separates the
//!   surface side from the open side. `v` is two-sided when, among its `k` nearest neighbours
//!   beside it (`|t·(q − v)| ≤ R/2`, `R` its `k`-th neighbour distance), some lie farther than
//!   [`SIDE_MARGIN`]`·R` on each side. A loop with more than [`MAX_TWO_SIDED`] of its vertices
//!   two-sided is rejected.
//! * **Folds**: a loop vertex whose neighbours' normals point away from its own (`n_q · n_v < 0`)
//!   for at least [`FOLD_SHARE`] of them sits on a fold. A loop whose median vertex does is
//!   rejected. This needs consistently oriented normals, so it is skipped when more than
//!   [`MAX_INCONSISTENT`] of all neighbour pairs of the cloud face away from each other (normals
//!   of a mixed-orientation file; estimated normals are oriented by propagation and pass).
//!
//! Rejected loops are counted ([`Rejected`]), never dropped silently; their points are interior
//! points of the result.
//!
//! **The constants**, measured on the vertex clouds of the 49 development-set meshes
//! (`benches/eval_boundary_real.py --set all`, both normal sources, 98 runs; a loop is true when
//! most of its vertices are mesh-boundary vertices) and on the random samples of
//! tests/boundary.rs:
//! * Two-sided share of true loops: at most 0.043 on the development set (0.083 on blade, whose
//!   walls are closer than its spacing) and 0.033 on the synthetic discs and spheres, against the
//!   limit 0.1. A margin of 0.25 R instead of 0.35 R gave 0.082 on the sphere with holes, too
//!   close.
//! * Fold median of true loops: at most 0.031 (blade's up to 0.5: its two walls 0.04 apart at a
//!   spacing of 0.187 are one sheet to any neighbourhood). Of the 177 false loops and chains, 41
//!   have a fold median of 0.25 or more and 24 a two-sided share above 0.1; 57 are rejected.
//! * Runs that meet their targets: 60 of 98 without the check, 66 with it; 64–67 for two-sided
//!   limits 0.05–0.15, margins 0.25–0.45 R and fold shares 0.2–0.35.

use rayon::prelude::*;

use crate::boundary::loops::RawLoop;
use crate::neighbourhood::Neighbourhoods;
use crate::types::{Point3, Vector3};

/// Side margin of the two-sided test, relative to the vertex's reach `R`.
pub const SIDE_MARGIN: f64 = 0.35;
/// Largest share of two-sided vertices a loop may have.
pub const MAX_TWO_SIDED: f64 = 0.1;
/// Share of a vertex's neighbours facing away from it from which it sits on a fold.
pub const FOLD_SHARE: f64 = 0.25;
/// Share of facing-away neighbour pairs in the whole cloud above which the normals are taken as
/// inconsistently oriented and the fold test is skipped (the development-set meshes' normals,
/// given or estimated, have at most 0.15; files with mixed face orientation about 0.46).
pub const MAX_INCONSISTENT: f64 = 0.25;

/// What the check rejected.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Rejected {
    /// Loops and chains with too many two-sided vertices.
    pub two_sided: usize,
    /// Loops and chains along a fold.
    pub folds: usize,
    /// Whether the fold test ran (the normals are consistently oriented).
    pub fold_test: bool,
}

/// Keeps the loops of `raw` (vertices numbered as `b_ids`, which maps them to the cloud) that
/// have the surface on one side (module docs).
pub(crate) fn one_sided(
    points: &[Point3],
    normals: &[Vector3],
    nb: &Neighbourhoods,
    b_ids: &[u32],
    raw: Vec<RawLoop>,
) -> (Vec<RawLoop>, Rejected) {
    let mut rejected = Rejected::default();
    if raw.is_empty() {
        return (raw, rejected);
    }
    let (away, pairs) = (0..nb.len())
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let row = nb.of(i);
            (row.iter().filter(|&&j| normals[j as usize].dot(normals[i]) < 0.0).count(), row.len())
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    rejected.fold_test = pairs > 0 && (away as f64) <= MAX_INCONSISTENT * pairs as f64;
    let verdicts: Vec<Verdict> = raw
        .par_iter()
        .map(|r| {
            let ids: Vec<usize> = r.vertices.iter().map(|&v| b_ids[v as usize] as usize).collect();
            verdict(points, normals, nb, &ids, r.closed, rejected.fold_test)
        })
        .collect();
    let mut kept = Vec::with_capacity(raw.len());
    for (r, v) in raw.into_iter().zip(verdicts) {
        match v {
            Verdict::OneSided => kept.push(r),
            Verdict::TwoSided => rejected.two_sided += 1,
            Verdict::Fold => rejected.folds += 1,
        }
    }
    (kept, rejected)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Verdict {
    OneSided,
    TwoSided,
    Fold,
}

/// The verdict on one loop given by its cloud indices `ids` (cyclic when `closed`).
fn verdict(
    points: &[Point3],
    normals: &[Vector3],
    nb: &Neighbourhoods,
    ids: &[usize],
    closed: bool,
    fold_test: bool,
) -> Verdict {
    let m = ids.len();
    if m < 3 {
        return Verdict::OneSided;
    }
    let inner = if closed { 0..m } else { 1..m - 1 };
    let tested = inner.len();
    let mut two_sided = 0usize;
    for a in inner {
        let (u, v, w) = (ids[(a + m - 1) % m], ids[a], ids[(a + 1) % m]);
        let t = (points[w] - points[u]).normalize_or_zero();
        let o = t.cross(normals[v]).normalize_or_zero();
        let Some(&reach) = nb.distances_of(v).last() else { continue };
        if t == Vector3::ZERO || o == Vector3::ZERO || reach == 0.0 {
            continue;
        }
        let (mut left, mut right) = (false, false);
        for &j in nb.of(v) {
            let d = points[j as usize] - points[v];
            if d.dot(t).abs() > 0.5 * reach {
                continue;
            }
            let side = d.dot(o);
            left |= side > SIDE_MARGIN * reach;
            right |= side < -SIDE_MARGIN * reach;
        }
        two_sided += usize::from(left && right);
    }
    if two_sided as f64 > MAX_TWO_SIDED * tested as f64 {
        return Verdict::TwoSided;
    }
    if fold_test {
        let mut shares: Vec<f64> = ids
            .iter()
            .map(|&v| {
                let row = nb.of(v);
                let away = row.iter().filter(|&&j| normals[j as usize].dot(normals[v]) < 0.0).count();
                away as f64 / row.len().max(1) as f64
            })
            .collect();
        if crate::linalg::median(&mut shares).is_some_and(|s| s >= FOLD_SHARE) {
            return Verdict::Fold;
        }
    }
    Verdict::OneSided
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbourhood::{compute, Neighbourhood};
    use crate::progress::NoProgress;
    use crate::spatial::KdTree;

    /// A grid on the plane z = 0 over `0 ≤ x < nx`, `0 ≤ y < ny` (spacing 1), normals +z.
    fn sheet(nx: usize, ny: usize) -> (Vec<Point3>, Vec<Vector3>) {
        let p: Vec<Point3> = (0..ny).flat_map(|y| (0..nx).map(move |x| Point3::new(x as f64, y as f64, 0.0))).collect();
        let n = vec![Vector3::Z; p.len()];
        (p, n)
    }

    fn knn(p: &[Point3]) -> Neighbourhoods {
        compute(&KdTree::new(p).expect("finite"), Neighbourhood::Knn { k: 16 }, &NoProgress).expect("enough points")
    }

    fn raw(vertices: Vec<u32>, closed: bool) -> RawLoop {
        RawLoop { vertices, closed, method: crate::boundary::LoopMethod::OpenChain, left_out: 0, non_edges: 0 }
    }

    #[test]
    fn an_edge_row_is_kept_and_a_middle_row_is_two_sided() {
        let (p, n) = sheet(30, 12);
        let nb = knn(&p);
        let ids: Vec<u32> = (0..p.len() as u32).collect();
        // The row y = 0 is the sheet's edge; the row y = 6 runs through its middle.
        let edge: Vec<u32> = (2..28).collect();
        let middle: Vec<u32> = (2..28).map(|x| 6 * 30 + x).collect();
        let (kept, rejected) = one_sided(&p, &n, &nb, &ids, vec![raw(edge.clone(), false), raw(middle, false)]);
        assert_eq!(kept.iter().map(|r| r.vertices.clone()).collect::<Vec<_>>(), vec![edge]);
        assert_eq!((rejected.two_sided, rejected.folds), (1, 0));
        assert!(rejected.fold_test);
    }

    #[test]
    fn a_fold_is_rejected_unless_the_normals_are_inconsistent() {
        // A sheet folded back over itself along y = 0: the lower leaf at z = 0 (normal −z), the
        // upper one at z = 0.3 (normal +z), both over y ≥ 0, so the fold line y = 0 looks like an
        // edge of either leaf in its own tangent plane.
        // The upper leaf is two rows wide, so most of the cloud is a plain sheet.
        let (lower, _) = sheet(30, 20);
        let mut p = lower.clone();
        p.extend(lower.iter().filter(|q| q.y < 2.0).map(|q| Point3::new(q.x + 0.5, q.y + 0.5, 0.3)));
        let mut n = vec![-Vector3::Z; lower.len()];
        n.resize(p.len(), Vector3::Z);
        let nb = knn(&p);
        let ids: Vec<u32> = (0..p.len() as u32).collect();
        let fold: Vec<u32> = (2..28).collect();
        let (kept, rejected) = one_sided(&p, &n, &nb, &ids, vec![raw(fold.clone(), false)]);
        assert!(kept.is_empty());
        assert_eq!((rejected.two_sided, rejected.folds, rejected.fold_test), (0, 1, true));
        // Random-looking signs (every other point flipped): the test is skipped.
        let flipped: Vec<Vector3> = n.iter().enumerate().map(|(i, &v)| if i % 2 == 0 { v } else { -v }).collect();
        let (kept, rejected) = one_sided(&p, &flipped, &nb, &ids, vec![raw(fold, false)]);
        assert_eq!(kept.len(), 1);
        assert!(!rejected.fold_test);
    }
}
