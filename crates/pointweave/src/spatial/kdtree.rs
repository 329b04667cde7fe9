//! A kd-tree with leaf buckets: exact kNN and ball queries (thesis §2.1, §2.4.1).
//!
//! The tree owns a copy of the points, reordered so that every leaf's points are contiguous in
//! memory. Each node is split at the median of its widest axis (`select_nth_unstable`), so the
//! tree is balanced and built in O(n log n); subtrees above a size threshold are built in parallel
//! with `rayon::join`, and the resulting tree does not depend on the number of threads (the shape
//! and point order are functions of the input only).
//!
//! Queries return exactly what [`BruteForce`](super::BruteForce) returns, ties and duplicates
//! included: distances are computed as `(p - q).length_squared()` on the original coordinates,
//! candidates are kept in a bounded list ordered by `(distance_squared, index)`, and a subtree is
//! skipped only when the squared distance to its bounding box is *strictly* greater than the
//! current k-th key (boxes at exactly the boundary distance may hold a tied point of smaller
//! index). The box distance is computed with the same floating-point operations in the same
//! order, so it never exceeds the distance of a point inside the box, even after rounding.
//!
//! Failure modes: none for finite input. A node whose points are all identical (a degenerate
//! box) becomes a leaf however many points it holds, its points in index order: a kNN query
//! takes the copies it needs from the front and stops (O(k), however many copies), while a ball
//! query around them returns, and so scans, them all.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::{check_points, Neighbour, SpatialError, SpatialIndex};
use crate::types::Point3;

/// Largest number of points in a leaf (unless all its points are identical).
const BUCKET: usize = 16;
/// Subtrees with more points than this are built in parallel.
const PARALLEL_BUILD: usize = 1 << 15;
/// Up to this `k` the best-k list is a sorted array; above it, a binary heap.
const SMALL_K: usize = 48;
/// Marks a leaf in [`Node::left`], and "no excluded index".
const NONE: u32 = u32::MAX;

/// A node: the tight bounding box of its points and either two children or a point range.
#[derive(Clone, Copy, Debug)]
struct Node {
    min: Point3,
    max: Point3,
    /// First point (into the reordered arrays).
    start: u32,
    /// One past the last point.
    end: u32,
    /// Left child, or [`NONE`] for a leaf.
    left: u32,
    /// Right child (unused for a leaf).
    right: u32,
}

/// An exact kd-tree over a copy of the points; see the [module documentation](self).
///
/// Memory: two copies of the points (original and reordered order), one `u32` per point and one
/// 64-byte node per ~6–12 points.
///
/// ```
/// use pointweave::spatial::{KdTree, SpatialIndex};
/// use pointweave::Point3;
///
/// let points = [Point3::ZERO, Point3::X, Point3::new(5.0, 0.0, 0.0)];
/// let tree = KdTree::new(&points).unwrap();
/// let mut out = Vec::new();
/// tree.knn(Point3::new(0.9, 0.0, 0.0), 2, f64::INFINITY, None, &mut out);
/// assert_eq!(out.iter().map(|n| n.index).collect::<Vec<_>>(), vec![1, 0]);
/// ```
#[derive(Clone, Debug)]
pub struct KdTree {
    /// The points in their original order (what [`SpatialIndex::points`] returns).
    original: Vec<Point3>,
    /// The points in tree order.
    leaf_points: Vec<Point3>,
    /// Original index of each point in tree order.
    ids: Vec<u32>,
    /// Nodes; the root is node 0 (absent when there are no points).
    nodes: Vec<Node>,
}

impl KdTree {
    /// Builds the tree over a copy of `points` in O(n log n).
    ///
    /// # Errors
    /// [`SpatialError::NonFinite`] naming the first point with a NaN or infinite coordinate,
    /// [`SpatialError::TooManyPoints`] beyond `u32::MAX` points (see [`check_points`]).
    pub fn new(points: &[Point3]) -> Result<Self, SpatialError> {
        check_points(points)?;
        let mut entries: Vec<(Point3, u32)> = points.iter().enumerate().map(|(i, p)| (*p, i as u32)).collect();
        let nodes = if entries.is_empty() { Vec::new() } else { build_parallel(&mut entries, 0) };
        let (reordered, ids) = entries.into_iter().unzip();
        Ok(Self { original: points.to_vec(), leaf_points: reordered, ids, nodes })
    }

    /// Number of nodes (leaves and internal nodes); for diagnostics.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The largest number of points in one leaf; for diagnostics (exceeds the bucket size only
    /// for leaves of identical points).
    pub fn max_leaf_size(&self) -> usize {
        self.nodes.iter().filter(|n| n.left == NONE).map(|n| (n.end - n.start) as usize).max().unwrap_or(0)
    }

    /// The original indices of the points in tree (leaf) order: a locality-preserving order,
    /// useful for querying all points cache-friendly.
    pub fn tree_order(&self) -> &[u32] {
        &self.ids
    }

    /// The nearest point to `query` within `max_distance` (inclusive) that `accept` (called with
    /// the point's original index) takes, or `None`; ties by the smaller index, as every query.
    /// The cost grows with the number of rejected points nearer than the answer (`accept` does
    /// not prune the search), so keep `max_distance` tight.
    ///
    /// ```
    /// use pointweave::spatial::KdTree;
    /// use pointweave::Point3;
    /// let points: Vec<Point3> = (0..10).map(|i| Point3::new(f64::from(i), 0.0, 0.0)).collect();
    /// let tree = KdTree::new(&points).unwrap();
    /// // The nearest point with an odd index, from x = 4.2.
    /// let hit = tree.nearest_where(Point3::new(4.2, 0.0, 0.0), 10.0, |i| i % 2 == 1).unwrap();
    /// assert_eq!(hit.index, 5);
    /// assert!(tree.nearest_where(Point3::ZERO, 0.5, |i| i > 0).is_none());
    /// ```
    pub fn nearest_where(
        &self,
        query: Point3,
        max_distance: f64,
        mut accept: impl FnMut(u32) -> bool,
    ) -> Option<Neighbour> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best: Option<Neighbour> = None;
        let mut bound = max_distance * max_distance;
        self.nearest_where_descend(0, query, &mut bound, &mut best, &mut accept);
        best
    }

    fn nearest_where_descend(
        &self,
        node: usize,
        q: Point3,
        bound: &mut f64,
        best: &mut Option<Neighbour>,
        accept: &mut impl FnMut(u32) -> bool,
    ) {
        let n = &self.nodes[node];
        if n.left == NONE {
            for j in n.start as usize..n.end as usize {
                let d2 = (self.leaf_points[j] - q).length_squared();
                if d2 > *bound {
                    continue;
                }
                let index = self.ids[j];
                let better = best.is_none_or(|b| precedes(d2, index, b.distance_squared, b.index));
                if better && accept(index) {
                    *best = Some(Neighbour { index, distance_squared: d2 });
                    *bound = d2;
                }
            }
            return;
        }
        let (a, b) = (n.left as usize, n.right as usize);
        let da = box_distance_squared(q, self.nodes[a].min, self.nodes[a].max);
        let db = box_distance_squared(q, self.nodes[b].min, self.nodes[b].max);
        let (first, d_first, second, d_second) = if da <= db { (a, da, b, db) } else { (b, db, a, da) };
        if d_first <= *bound {
            self.nearest_where_descend(first, q, bound, best, accept);
        }
        if d_second <= *bound {
            self.nearest_where_descend(second, q, bound, best, accept);
        }
    }

    /// Appends to `out` every point with squared distance `<= max2`, unsorted.
    fn collect_within(&self, node: usize, q: Point3, max2: f64, exclude: u32, out: &mut Vec<Neighbour>) {
        let n = &self.nodes[node];
        if box_distance_squared(q, n.min, n.max) > max2 {
            return;
        }
        if n.left == NONE {
            for j in n.start as usize..n.end as usize {
                let distance_squared = (self.leaf_points[j] - q).length_squared();
                if distance_squared <= max2 {
                    let index = self.ids[j];
                    if index != exclude {
                        out.push(Neighbour { index, distance_squared });
                    }
                }
            }
        } else {
            self.collect_within(n.left as usize, q, max2, exclude, out);
            self.collect_within(n.right as usize, q, max2, exclude, out);
        }
    }

    /// Depth-first kNN descent, nearer child first, skipping a subtree only when its box is
    /// strictly farther than the current bound. Generic over the candidate list (sorted array for
    /// small `k`, heap for large `k`); both see the same candidates in the same order.
    fn knn_descend<B: Candidates>(&self, node: usize, q: Point3, best: &mut B, exclude: u32) {
        let n = &self.nodes[node];
        if n.left == NONE {
            let (start, end) = (n.start as usize, n.end as usize);
            if end - start <= BUCKET {
                // Distances first (independent, so they pipeline), then the bounded insertions.
                let mut d = [0.0f64; BUCKET];
                for (slot, p) in d.iter_mut().zip(&self.leaf_points[start..end]) {
                    *slot = (*p - q).length_squared();
                }
                for (j, &d2) in (start..end).zip(&d) {
                    if d2 <= best.bound() {
                        let index = self.ids[j];
                        if index != exclude {
                            best.push(d2, index);
                        }
                    }
                }
                return;
            }
            // Only a leaf of identical points is this large. Its points are in index order, so
            // once one copy fails to make the list no later copy can: O(k), not O(copies).
            let d2 = (self.leaf_points[start] - q).length_squared();
            if d2 <= best.bound() {
                for &index in &self.ids[start..end] {
                    if index != exclude && !best.push(d2, index) {
                        break;
                    }
                }
            }
            return;
        }
        let (a, b) = (n.left as usize, n.right as usize);
        let da = box_distance_squared(q, self.nodes[a].min, self.nodes[a].max);
        let db = box_distance_squared(q, self.nodes[b].min, self.nodes[b].max);
        let (first, d_first, second, d_second) = if da <= db { (a, da, b, db) } else { (b, db, a, da) };
        if d_first <= best.bound() {
            self.knn_descend(first, q, best, exclude);
            if d_second <= best.bound() {
                self.knn_descend(second, q, best, exclude);
            }
        }
    }
}

impl SpatialIndex for KdTree {
    fn points(&self) -> &[Point3] {
        &self.original
    }

    fn knn(&self, query: Point3, k: usize, max_distance: f64, exclude: Option<u32>, out: &mut Vec<Neighbour>) {
        out.clear();
        if k == 0 || self.nodes.is_empty() {
            return;
        }
        let max2 = max_distance * max_distance;
        let exclude = exclude.unwrap_or(NONE);
        if k >= self.leaf_points.len() {
            // Every point within the limit qualifies.
            self.collect_within(0, query, max2, exclude, out);
            out.sort_unstable_by(Neighbour::cmp_key);
            out.truncate(k);
        } else if k <= SMALL_K {
            let mut best = SortedBest::new(k, max2);
            self.knn_descend(0, query, &mut best, exclude);
            best.finish(out);
        } else {
            let mut best = HeapBest { k, bound: max2, heap: BinaryHeap::with_capacity(k + 1) };
            self.knn_descend(0, query, &mut best, exclude);
            out.extend(best.heap.into_iter().map(|Key(distance_squared, index)| Neighbour { index, distance_squared }));
            out.sort_unstable_by(Neighbour::cmp_key);
        }
    }

    fn ball(&self, query: Point3, radius: f64, exclude: Option<u32>, out: &mut Vec<Neighbour>) {
        out.clear();
        if self.nodes.is_empty() {
            return;
        }
        self.collect_within(0, query, radius * radius, exclude.unwrap_or(NONE), out);
        out.sort_unstable_by(Neighbour::cmp_key);
    }
}

/// Squared distance from `q` to the box `[min, max]` (zero inside), computed so that it never
/// exceeds `(p - q).length_squared()` for any `p` in the box: per axis the gap `min - q` or
/// `q - max` is at most `|p - q|` after rounding (subtraction rounds monotonically), and the
/// squares are summed in the same order as `DVec3::length_squared`.
#[inline]
pub(crate) fn box_distance_squared(q: Point3, min: Point3, max: Point3) -> f64 {
    let gap = (min - q).max(q - max).max(Point3::ZERO);
    gap.length_squared()
}

/// Whether `(d2, index)` precedes `(bd2, bindex)` in the `(distance, index)` order.
#[inline]
fn precedes(d2: f64, index: u32, bd2: f64, bindex: u32) -> bool {
    d2 < bd2 || (d2 == bd2 && index < bindex)
}

/// A bounded list of the best `k` candidates in `(distance_squared, index)` order.
trait Candidates {
    /// The squared distance a new candidate may not exceed: the limit while the list is not
    /// full, then the k-th distance.
    fn bound(&self) -> f64;
    /// Offers a candidate with `d2 <= bound()`; returns whether it was kept.
    fn push(&mut self, d2: f64, index: u32) -> bool;
}

/// The best `k` candidates in a fixed array (small `k`). While fewer than `k` candidates have
/// been seen they are appended unsorted (`bound` is the limit); the moment the list fills it is
/// sorted once by `(distance_squared, index)` and `bound` becomes the k-th distance; from then on
/// a better candidate is inserted in order and the worst dropped. The kept set is the same as
/// one-by-one sorted insertion would keep: the `k` smallest keys in a strict total order.
struct SortedBest {
    k: usize,
    len: usize,
    bound: f64,
    list: [Neighbour; SMALL_K],
}

impl SortedBest {
    fn new(k: usize, bound: f64) -> Self {
        debug_assert!((1..=SMALL_K).contains(&k));
        Self { k, len: 0, bound, list: [Neighbour { index: 0, distance_squared: 0.0 }; SMALL_K] }
    }

    /// Writes the candidates, sorted, to `out` (after `out.clear()`).
    fn finish(mut self, out: &mut Vec<Neighbour>) {
        let list = &mut self.list[..self.len];
        if self.len < self.k {
            list.sort_unstable_by(Neighbour::cmp_key);
        }
        out.extend_from_slice(list);
    }
}

impl Candidates for SortedBest {
    #[inline(always)]
    fn bound(&self) -> f64 {
        self.bound
    }

    #[inline(always)]
    fn push(&mut self, d2: f64, index: u32) -> bool {
        let k = self.k;
        if self.len < k {
            self.list[self.len] = Neighbour { index, distance_squared: d2 };
            self.len += 1;
            if self.len == k {
                let list = &mut self.list[..k];
                list.sort_unstable_by(Neighbour::cmp_key);
                self.bound = list[k - 1].distance_squared;
            }
            return true;
        }
        let list = &mut self.list[..k];
        let last = list[k - 1];
        if !precedes(d2, index, last.distance_squared, last.index) {
            return false;
        }
        // Shift larger entries up one slot, then drop the candidate into the gap.
        let mut pos = k - 1;
        while pos > 0 && precedes(d2, index, list[pos - 1].distance_squared, list[pos - 1].index) {
            list[pos] = list[pos - 1];
            pos -= 1;
        }
        list[pos] = Neighbour { index, distance_squared: d2 };
        self.bound = list[k - 1].distance_squared;
        true
    }
}

/// A heap key ordered by `(distance_squared, index)`.
#[derive(Clone, Copy, Debug)]
struct Key(f64, u32);

impl PartialEq for Key {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Key {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0).then(self.1.cmp(&other.1))
    }
}

/// The best `k` candidates in a max-heap (large `k`).
struct HeapBest {
    k: usize,
    bound: f64,
    heap: BinaryHeap<Key>,
}

impl Candidates for HeapBest {
    #[inline]
    fn bound(&self) -> f64 {
        self.bound
    }

    #[inline]
    fn push(&mut self, d2: f64, index: u32) -> bool {
        if self.heap.len() == self.k {
            let worst = *self.heap.peek().expect("k >= 1");
            if !precedes(d2, index, worst.0, worst.1) {
                return false;
            }
            self.heap.pop();
        }
        self.heap.push(Key(d2, index));
        if self.heap.len() == self.k {
            self.bound = self.heap.peek().expect("k >= 1").0;
        }
        true
    }
}

/// Tight bounding box of the entries.
fn bounds(entries: &[(Point3, u32)]) -> (Point3, Point3) {
    let first = entries[0].0;
    entries.iter().fold((first, first), |(lo, hi), (p, _)| (lo.min(*p), hi.max(*p)))
}

/// Splits `entries` (non-empty) at the median of the widest axis, or returns `None` for a leaf.
fn split(entries: &mut [(Point3, u32)], min: Point3, max: Point3) -> Option<usize> {
    let extent = max - min;
    if entries.len() <= BUCKET {
        return None;
    }
    if extent.max_element() <= 0.0 {
        // A leaf of identical points, in index order: kNN queries stop at the first copy that
        // does not make the list (`KdTree::knn_descend`).
        entries.sort_unstable_by_key(|e| e.1);
        return None;
    }
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = entries.len() / 2;
    // A total order (coordinate, then index) makes the partition a function of the input alone.
    entries.select_nth_unstable_by(mid, |a, b| a.0[axis].total_cmp(&b.0[axis]).then(a.1.cmp(&b.1)));
    Some(mid)
}

/// Builds the subtree over `entries` (whose first point has tree position `offset`), appending
/// its nodes to `nodes`; returns the subtree root's node index.
fn build_sequential(entries: &mut [(Point3, u32)], offset: usize, nodes: &mut Vec<Node>) -> u32 {
    let (min, max) = bounds(entries);
    let me = nodes.len();
    nodes.push(Node { min, max, start: offset as u32, end: (offset + entries.len()) as u32, left: NONE, right: NONE });
    if let Some(mid) = split(entries, min, max) {
        let (lo, hi) = entries.split_at_mut(mid);
        let left = build_sequential(lo, offset, nodes);
        let right = build_sequential(hi, offset + mid, nodes);
        nodes[me].left = left;
        nodes[me].right = right;
    }
    me as u32
}

/// Builds the subtree over `entries` with `rayon::join` above [`PARALLEL_BUILD`] points; returns
/// its nodes with the root first and child links relative to the returned vector. The layout is
/// the same as a sequential build's for any thread count.
fn build_parallel(entries: &mut [(Point3, u32)], offset: usize) -> Vec<Node> {
    if entries.len() <= PARALLEL_BUILD {
        let mut nodes = Vec::with_capacity(2 * entries.len() / BUCKET + 1);
        build_sequential(entries, offset, &mut nodes);
        return nodes;
    }
    let (min, max) = bounds(entries);
    let root = Node { min, max, start: offset as u32, end: (offset + entries.len()) as u32, left: NONE, right: NONE };
    let Some(mid) = split(entries, min, max) else {
        return vec![root];
    };
    let (lo, hi) = entries.split_at_mut(mid);
    let (left, right) = rayon::join(|| build_parallel(lo, offset), || build_parallel(hi, offset + mid));
    let mut nodes = Vec::with_capacity(1 + left.len() + right.len());
    nodes.push(Node { left: 1, right: 1 + left.len() as u32, ..root });
    let right_shift = nodes[0].right;
    for (part, shift) in [(left, 1u32), (right, right_shift)] {
        nodes.extend(part.into_iter().map(|mut n| {
            if n.left != NONE {
                n.left += shift;
                n.right += shift;
            }
            n
        }));
    }
    nodes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::BruteForce;

    fn lcg_points(n: usize, seed: u64) -> Vec<Point3> {
        pointweave_testkit::shapes::uniform_cube(n, seed)
    }

    #[test]
    fn structure_is_consistent() {
        let pts = lcg_points(5000, 7);
        let tree = KdTree::new(&pts).unwrap();
        // Every point appears once, leaves partition the range, boxes contain their points.
        let mut seen = vec![false; pts.len()];
        for &i in tree.tree_order() {
            assert!(!std::mem::replace(&mut seen[i as usize], true));
        }
        for n in &tree.nodes {
            for j in n.start as usize..n.end as usize {
                let p = tree.leaf_points[j];
                assert!(p.cmpge(n.min).all() && p.cmple(n.max).all());
                assert_eq!(p, pts[tree.ids[j] as usize]);
            }
            if n.left != NONE {
                let (l, r) = (&tree.nodes[n.left as usize], &tree.nodes[n.right as usize]);
                assert_eq!((l.start, l.end, r.start, r.end), (n.start, l.end, l.end, n.end));
            }
        }
        assert!(tree.max_leaf_size() <= BUCKET);
    }

    #[test]
    fn parallel_build_equals_sequential_layout() {
        let pts = lcg_points(3 * PARALLEL_BUILD, 11);
        let tree = KdTree::new(&pts).unwrap();
        let mut entries: Vec<(Point3, u32)> = pts.iter().enumerate().map(|(i, p)| (*p, i as u32)).collect();
        let mut nodes = Vec::new();
        build_sequential(&mut entries, 0, &mut nodes);
        // Same point order and same node set (pre-order layouts coincide).
        assert_eq!(entries.iter().map(|e| e.1).collect::<Vec<_>>(), tree.ids);
        assert_eq!(nodes.len(), tree.nodes.len());
        for (a, b) in nodes.iter().zip(&tree.nodes) {
            assert_eq!(
                (a.start, a.end, a.left, a.right, a.min, a.max),
                (b.start, b.end, b.left, b.right, b.min, b.max)
            );
        }
    }

    #[test]
    fn knn_small_and_heap_paths_match_brute_force() {
        let pts = lcg_points(2000, 3);
        let tree = KdTree::new(&pts).unwrap();
        let bf = BruteForce::new(&pts).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for (i, k) in [(0usize, 1usize), (5, 16), (17, 48), (99, 49), (1234, 300), (1999, 1999), (3, 5000)] {
            tree.knn(pts[i], k, f64::INFINITY, Some(i as u32), &mut a);
            bf.knn(pts[i], k, f64::INFINITY, Some(i as u32), &mut b);
            assert_eq!(a, b, "k = {k}");
            tree.knn(pts[i], k, 0.05, None, &mut a);
            bf.knn(pts[i], k, 0.05, None, &mut b);
            assert_eq!(a, b, "k = {k}, limited");
        }
    }

    #[test]
    fn nearest_where_matches_a_filtered_brute_force_scan() {
        let pts = lcg_points(3000, 5);
        let tree = KdTree::new(&pts).unwrap();
        for (q, reach, modulus) in [(17usize, 0.2, 3u32), (400, 0.05, 7), (2999, 2.0, 1000), (5, 1e-9, 2)] {
            let accept = |i: u32| i % modulus == 1;
            let query = pts[q];
            let expected = pts
                .iter()
                .enumerate()
                .map(|(i, p)| (i as u32, (*p - query).length_squared()))
                .filter(|&(i, d2)| accept(i) && d2 <= reach * reach)
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            let got = tree.nearest_where(query, reach, accept).map(|n| (n.index, n.distance_squared));
            assert_eq!(got, expected, "query {q} reach {reach} modulus {modulus}");
        }
    }

    #[test]
    fn knn_among_many_copies_matches_brute_force() {
        // 3000 copies of one position spread through 700 other points: the copies' leaf is
        // cut short at the first rejected copy; the answers are still brute force's.
        let mut pts = lcg_points(700, 5);
        for i in 0..3000 {
            pts.insert((i * 7) % (pts.len() + 1), Point3::splat(0.5));
        }
        let tree = KdTree::new(&pts).unwrap();
        let bf = BruteForce::new(&pts).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for i in (0..pts.len()).step_by(37) {
            for k in [1usize, 8, 40, 3500] {
                for q in [pts[i], Point3::splat(0.5001)] {
                    tree.knn(q, k, f64::INFINITY, Some(i as u32), &mut a);
                    bf.knn(q, k, f64::INFINITY, Some(i as u32), &mut b);
                    assert_eq!(a, b, "query {i}, k = {k}");
                }
            }
        }
    }

    #[test]
    fn identical_points_make_one_leaf() {
        let pts = vec![Point3::splat(2.5); 1000];
        let tree = KdTree::new(&pts).unwrap();
        assert_eq!(tree.node_count(), 1);
        let mut out = Vec::new();
        tree.knn(Point3::splat(2.5), 3, f64::INFINITY, Some(1), &mut out);
        assert_eq!(out.iter().map(|n| n.index).collect::<Vec<_>>(), vec![0, 2, 3]);
    }

    #[test]
    fn empty_tree_answers_nothing() {
        let tree = KdTree::new(&[]).unwrap();
        let mut out = vec![Neighbour { index: 0, distance_squared: 0.0 }];
        tree.knn(Point3::ZERO, 3, f64::INFINITY, None, &mut out);
        assert!(out.is_empty());
        tree.ball(Point3::ZERO, 1.0, None, &mut out);
        assert!(out.is_empty());
        assert!(tree.is_empty());
        assert_eq!(
            KdTree::new(&[Point3::ZERO, Point3::new(0.0, f64::INFINITY, 0.0)]).unwrap_err(),
            SpatialError::NonFinite { point: 1 }
        );
    }
}
