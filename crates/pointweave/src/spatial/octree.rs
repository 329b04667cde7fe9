//! The thesis's octree: cubic cells split in eight until a cell holds at most `n_g` points
//! (granularity, thesis example `n_g = 10`), with ball queries by descent and kNN by an adaptive
//! radius (thesis §2.1, §2.6).
//!
//! kNN by adaptive radius: descend to the deepest cell containing the query, estimate the radius
//! whose ball holds `k` points at that cell's density, `r = side · (3k / (4π m))^(1/3)` for `m`
//! points in a cell of side `side` (times 1.5, so that one pass usually suffices); double `r`
//! until at least `k` points (other than the excluded one) lie within it, then run a final ball
//! query and keep the `k` best. Because every point outside the ball is farther than every point
//! inside, the result equals the exact kNN, so it matches [`BruteForce`](super::BruteForce)
//! exactly (same distance expression, same `(distance_squared, index)` order, same
//! `max_distance` limit).
//!
//! Pruning uses the tight bounding box of each cell's points with the same rounding-safe box
//! distance as the [`KdTree`](super::KdTree). Failure modes: clusters of more than `n_g`
//! identical (or nearly identical) points cannot be separated; subdivision stops at
//! [`OctreeParams::max_depth`] or when a cell's points are all identical, leaving a larger leaf.
//! Adaptive kNN is slower than the kd-tree's best-first search (each doubling repeats a ball
//! count); it is kept as the thesis's method and as a second independent index for testing.

use super::kdtree::box_distance_squared;
use super::{check_points, Neighbour, SpatialError, SpatialIndex};
use crate::types::{Aabb, Point3};

/// The initial kNN radius is this multiple of the density estimate (a ball expected to hold
/// about `1.5³ k ≈ 3.4 k` points, so that most queries need a single count pass).
const INITIAL_RADIUS_FACTOR: f64 = 1.5;
/// The radius grows by this factor while the ball holds fewer than `k` points (the thesis
/// doubles it).
const RADIUS_GROWTH: f64 = 2.0;
/// "No child" and "no excluded index".
const NONE: u32 = u32::MAX;

/// Parameters of [`Octree::with_params`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OctreeParams {
    /// Largest number of points in a leaf cell, `n_g` in the thesis. Default 10. Values below 1
    /// are treated as 1.
    pub granularity: usize,
    /// Largest depth of a cell below the root; deeper cells are not split whatever their count.
    /// Default 32 (cells down to 2⁻³² of the root's side).
    pub max_depth: usize,
}

impl Default for OctreeParams {
    fn default() -> Self {
        Self { granularity: 10, max_depth: 32 }
    }
}

/// A cell of the octree.
#[derive(Clone, Copy, Debug)]
struct Cell {
    /// Tight bounding box of the cell's points.
    min: Point3,
    max: Point3,
    /// Centre of the cubic cell.
    center: Point3,
    /// Side length of the cubic cell.
    side: f64,
    /// Point range in tree order.
    start: u32,
    end: u32,
    /// Child cell per octant (bit 0: x ≥ centre, bit 1: y, bit 2: z), or [`NONE`]. All [`NONE`]
    /// for a leaf.
    children: [u32; 8],
    /// Whether the cell has no children.
    leaf: bool,
}

impl Cell {
    fn is_leaf(&self) -> bool {
        self.leaf
    }

    fn count(&self) -> usize {
        (self.end - self.start) as usize
    }
}

/// An octree over a copy of the points; see the [module documentation](self).
///
/// ```
/// use pointweave::spatial::{Octree, SpatialIndex};
/// use pointweave::Point3;
///
/// let points: Vec<Point3> = (0..100).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
/// let tree = Octree::new(&points).unwrap();
/// let mut out = Vec::new();
/// tree.knn(Point3::new(10.2, 0.0, 0.0), 3, f64::INFINITY, None, &mut out);
/// assert_eq!(out.iter().map(|n| n.index).collect::<Vec<_>>(), vec![10, 11, 9]);
/// ```
#[derive(Clone, Debug)]
pub struct Octree {
    original: Vec<Point3>,
    leaf_points: Vec<Point3>,
    ids: Vec<u32>,
    cells: Vec<Cell>,
    params: OctreeParams,
}

impl Octree {
    /// Builds the octree with the default granularity (10 points per leaf).
    ///
    /// # Errors
    /// As [`Octree::with_params`].
    pub fn new(points: &[Point3]) -> Result<Self, SpatialError> {
        Self::with_params(points, OctreeParams::default())
    }

    /// Builds the octree over a copy of `points`, O(n · depth).
    ///
    /// # Errors
    /// [`SpatialError::NonFinite`] naming the first point with a NaN or infinite coordinate,
    /// [`SpatialError::TooManyPoints`] beyond `u32::MAX` points (see [`check_points`]).
    pub fn with_params(points: &[Point3], params: OctreeParams) -> Result<Self, SpatialError> {
        check_points(points)?;
        let params = OctreeParams { granularity: params.granularity.max(1), ..params };
        let mut entries: Vec<(Point3, u32)> = points.iter().enumerate().map(|(i, p)| (*p, i as u32)).collect();
        let mut cells = Vec::new();
        if let Some(bounds) = Aabb::from_points(points) {
            let side = bounds.size().max_element();
            let center = bounds.min + Point3::splat(side * 0.5);
            build(&mut entries, 0, center, side, 0, &params, &mut cells);
        }
        let (reordered, ids) = entries.into_iter().unzip();
        Ok(Self { original: points.to_vec(), leaf_points: reordered, ids, cells, params })
    }

    /// The parameters the tree was built with (granularity clamped to at least 1).
    pub fn params(&self) -> OctreeParams {
        self.params
    }

    /// Number of cells (leaves and internal cells); for diagnostics.
    pub fn cell_count(&self) -> usize {
        self.cells.len()
    }

    /// Depth of the deepest leaf; for diagnostics.
    pub fn depth(&self) -> usize {
        fn rec(t: &Octree, c: usize) -> usize {
            t.cells[c].children.iter().filter(|&&x| x != NONE).map(|&x| 1 + rec(t, x as usize)).max().unwrap_or(0)
        }
        if self.cells.is_empty() {
            0
        } else {
            rec(self, 0)
        }
    }

    /// Appends every point with squared distance `<= max2` to `out`, unsorted.
    fn collect_within(&self, cell: usize, q: Point3, max2: f64, exclude: u32, out: &mut Vec<Neighbour>) {
        let c = &self.cells[cell];
        if box_distance_squared(q, c.min, c.max) > max2 {
            return;
        }
        if c.is_leaf() {
            for j in c.start as usize..c.end as usize {
                let distance_squared = (self.leaf_points[j] - q).length_squared();
                if distance_squared <= max2 && self.ids[j] != exclude {
                    out.push(Neighbour { index: self.ids[j], distance_squared });
                }
            }
        } else {
            for &child in &c.children {
                if child != NONE {
                    self.collect_within(child as usize, q, max2, exclude, out);
                }
            }
        }
    }

    /// Counts points with squared distance `<= max2`, stopping once `need` are found.
    fn count_within(&self, cell: usize, q: Point3, max2: f64, exclude: u32, need: usize, count: &mut usize) {
        let c = &self.cells[cell];
        if *count >= need || box_distance_squared(q, c.min, c.max) > max2 {
            return;
        }
        if c.is_leaf() {
            for j in c.start as usize..c.end as usize {
                if (self.leaf_points[j] - q).length_squared() <= max2 && self.ids[j] != exclude {
                    *count += 1;
                }
            }
        } else {
            for &child in &c.children {
                if child != NONE {
                    self.count_within(child as usize, q, max2, exclude, need, count);
                }
            }
        }
    }

    /// The starting radius of the adaptive kNN search: the ball that holds `k` points at the
    /// density of the deepest cell containing `q`.
    fn initial_radius(&self, q: Point3, k: usize) -> f64 {
        let mut cell = 0usize;
        loop {
            let c = &self.cells[cell];
            let octant = octant_of(q, c.center);
            let next = c.children[octant];
            if next == NONE || !contains_cell(&self.cells[next as usize], q) {
                break;
            }
            cell = next as usize;
        }
        let c = &self.cells[cell];
        INITIAL_RADIUS_FACTOR * c.side * (3.0 * k as f64 / (4.0 * std::f64::consts::PI * c.count() as f64)).cbrt()
    }
}

/// Whether `q` lies in the cubic cell (closed box).
fn contains_cell(c: &Cell, q: Point3) -> bool {
    let h = Point3::splat(c.side * 0.5);
    q.cmpge(c.center - h).all() && q.cmple(c.center + h).all()
}

/// The octant of `p` relative to `center`.
#[inline]
fn octant_of(p: Point3, center: Point3) -> usize {
    usize::from(p.x >= center.x) | usize::from(p.y >= center.y) << 1 | usize::from(p.z >= center.z) << 2
}

/// Moves the entries satisfying `pred` to the front, keeping the algorithm deterministic;
/// returns how many satisfy it.
fn partition(entries: &mut [(Point3, u32)], pred: impl Fn(&Point3) -> bool) -> usize {
    let mut first = 0;
    for j in 0..entries.len() {
        if pred(&entries[j].0) {
            entries.swap(first, j);
            first += 1;
        }
    }
    first
}

/// Builds the cell `(center, side)` over `entries` (tree positions from `offset`) and its
/// descendants, appending them to `cells`; returns the cell's index.
fn build(
    entries: &mut [(Point3, u32)],
    offset: usize,
    center: Point3,
    side: f64,
    depth: usize,
    params: &OctreeParams,
    cells: &mut Vec<Cell>,
) -> u32 {
    let first = entries[0].0;
    let (min, max) = entries.iter().fold((first, first), |(lo, hi), (p, _)| (lo.min(*p), hi.max(*p)));
    let me = cells.len();
    cells.push(Cell {
        min,
        max,
        center,
        side,
        start: offset as u32,
        end: (offset + entries.len()) as u32,
        children: [NONE; 8],
        leaf: true,
    });
    if entries.len() <= params.granularity || depth >= params.max_depth || min == max {
        return me as u32;
    }
    // Three partitions sort the entries by octant: by z, then y within each half, then x.
    let mut bounds = [0usize; 9];
    bounds[8] = entries.len();
    bounds[4] = partition(entries, |p| p.z < center.z);
    for (lo, hi) in [(0usize, 4usize), (4, 8)] {
        let (a, b) = (bounds[lo], bounds[hi]);
        bounds[lo + 2] = a + partition(&mut entries[a..b], |p| p.y < center.y);
    }
    for lo in [0usize, 2, 4, 6] {
        let (a, b) = (bounds[lo], bounds[lo + 2]);
        bounds[lo + 1] = a + partition(&mut entries[a..b], |p| p.x < center.x);
    }
    let quarter = side * 0.25;
    for octant in 0..8 {
        let (a, b) = (bounds[octant], bounds[octant + 1]);
        if a == b {
            continue;
        }
        let sign = |bit: usize| if octant & bit != 0 { quarter } else { -quarter };
        let child_center = center + Point3::new(sign(1), sign(2), sign(4));
        let child = build(&mut entries[a..b], offset + a, child_center, side * 0.5, depth + 1, params, cells);
        cells[me].children[octant] = child;
        cells[me].leaf = false;
    }
    me as u32
}

impl SpatialIndex for Octree {
    fn points(&self) -> &[Point3] {
        &self.original
    }

    fn knn(&self, query: Point3, k: usize, max_distance: f64, exclude: Option<u32>, out: &mut Vec<Neighbour>) {
        out.clear();
        if k == 0 || self.cells.is_empty() {
            return;
        }
        let max2 = max_distance * max_distance;
        let exclude = exclude.unwrap_or(NONE);
        let root = &self.cells[0];
        // No point is farther than the farthest corner of the root's box.
        let far = (query - root.min).abs().max((query - root.max).abs()).length();
        let mut r = self.initial_radius(query, k);
        if !(r > 0.0 && r.is_finite()) {
            r = far / 1024.0;
        }
        let r2 = loop {
            let r2 = r * r;
            // Stop growing once the ball reaches the limit or covers every point (also when a
            // comparison is with NaN).
            let less = |a: f64, b: f64| a.partial_cmp(&b) == Some(std::cmp::Ordering::Less);
            if !less(r2, max2) || !less(r, far) {
                break max2;
            }
            let mut count = 0;
            self.count_within(0, query, r2, exclude, k, &mut count);
            if count >= k {
                break r2;
            }
            r *= RADIUS_GROWTH;
        };
        self.collect_within(0, query, r2, exclude, out);
        if out.len() > k {
            out.select_nth_unstable_by(k - 1, Neighbour::cmp_key);
            out.truncate(k);
        }
        out.sort_unstable_by(Neighbour::cmp_key);
    }

    fn ball(&self, query: Point3, radius: f64, exclude: Option<u32>, out: &mut Vec<Neighbour>) {
        out.clear();
        if self.cells.is_empty() {
            return;
        }
        self.collect_within(0, query, radius * radius, exclude.unwrap_or(NONE), out);
        out.sort_unstable_by(Neighbour::cmp_key);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::BruteForce;

    fn points(n: usize, seed: u64) -> Vec<Point3> {
        // A flat box [0, 1) x [0, 0.5) x [0, 0.01): the octree must cope with very unequal extents.
        let mut rng = pointweave_testkit::Rng::new(seed);
        (0..n).map(|_| Point3::new(rng.uniform(), rng.uniform() * 0.5, rng.uniform() * 0.01)).collect()
    }

    #[test]
    fn cells_respect_granularity_and_contain_their_points() {
        let pts = points(3000, 5);
        let tree = Octree::with_params(&pts, OctreeParams { granularity: 7, ..Default::default() }).unwrap();
        for c in &tree.cells {
            if c.is_leaf() {
                assert!(c.count() <= 7);
            }
            let h = Point3::splat(c.side * 0.5);
            for j in c.start as usize..c.end as usize {
                let p = tree.leaf_points[j];
                assert!(p.cmpge(c.min).all() && p.cmple(c.max).all());
                // The nominal cube `center ± side/2` is computed in floating point (`center = min +
                // side/2`, then `center - side/2`), so it may miss the tight box by a rounding:
                // allow 2 ulps of the magnitudes involved.
                let slack = Point3::splat(2.0 * f64::EPSILON * (c.center.abs().max_element() + c.side));
                assert!(
                    p.cmpge(c.center - h - slack).all() && p.cmple(c.center + h + slack).all(),
                    "point {j} {p} outside the cube of centre {} side {}",
                    c.center,
                    c.side
                );
            }
        }
        let mut ids = tree.ids.clone();
        ids.sort_unstable();
        assert_eq!(ids, (0..3000).collect::<Vec<u32>>());
        assert!(tree.depth() > 2);
    }

    #[test]
    fn knn_matches_brute_force_including_far_queries() {
        let pts = points(2000, 9);
        let tree = Octree::new(&pts).unwrap();
        let bf = BruteForce::new(&pts).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let queries = [pts[3], Point3::new(50.0, -3.0, 2.0), Point3::new(0.5, 0.25, 0.005), Point3::splat(-1e-9)];
        for q in queries {
            for k in [1, 10, 64, 1999, 2000, 5000] {
                tree.knn(q, k, f64::INFINITY, Some(3), &mut a);
                bf.knn(q, k, f64::INFINITY, Some(3), &mut b);
                assert_eq!(a, b, "q = {q}, k = {k}");
                tree.knn(q, k, 0.1, None, &mut a);
                bf.knn(q, k, 0.1, None, &mut b);
                assert_eq!(a, b, "q = {q}, k = {k}, limited");
            }
        }
    }

    #[test]
    fn identical_points_stop_subdividing() {
        let mut pts = vec![Point3::splat(3.0); 500];
        pts.push(Point3::splat(4.0));
        let tree = Octree::new(&pts).unwrap();
        assert!(tree.depth() <= 2, "depth {}", tree.depth());
        let mut out = Vec::new();
        tree.knn(Point3::splat(4.0), 2, f64::INFINITY, Some(500), &mut out);
        assert_eq!(out.iter().map(|n| n.index).collect::<Vec<_>>(), vec![0, 1]);
    }
}
