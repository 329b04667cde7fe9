//! Disjoint sets (union–find) over `u32` vertex indices.
//!
//! Union by rank with path halving: `find` and `union` run in amortised inverse-Ackermann time.
//! The structure is sequential and fully deterministic: the same sequence of unions gives the
//! same representatives.

/// Disjoint sets of the vertices `0..len`.
#[derive(Clone, Debug)]
pub struct UnionFind {
    parent: Vec<u32>,
    rank: Vec<u8>,
    sets: usize,
}

impl UnionFind {
    /// `len` singleton sets.
    ///
    /// # Panics
    /// If `len` exceeds `u32::MAX` (callers validate point counts before).
    pub fn new(len: usize) -> Self {
        assert!(len <= u32::MAX as usize, "UnionFind supports at most u32::MAX elements");
        Self { parent: (0..len as u32).collect(), rank: vec![0; len], sets: len }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    /// Whether there are no elements.
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// Number of disjoint sets.
    pub fn set_count(&self) -> usize {
        self.sets
    }

    /// The representative of the set containing `x` (halves the path on the way).
    #[inline]
    pub fn find(&mut self, mut x: u32) -> u32 {
        loop {
            let p = self.parent[x as usize];
            if p == x {
                return x;
            }
            let gp = self.parent[p as usize];
            self.parent[x as usize] = gp;
            x = gp;
        }
    }

    /// Joins the sets of `a` and `b`; returns whether they were different sets.
    #[inline]
    pub fn union(&mut self, a: u32, b: u32) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        let (lo, hi) = match self.rank[ra as usize].cmp(&self.rank[rb as usize]) {
            std::cmp::Ordering::Less => (ra, rb),
            std::cmp::Ordering::Greater => (rb, ra),
            std::cmp::Ordering::Equal => {
                self.rank[ra as usize] += 1;
                (rb, ra)
            }
        };
        self.parent[lo as usize] = hi;
        self.sets -= 1;
        true
    }

    /// Whether `a` and `b` are in the same set.
    pub fn same(&mut self, a: u32, b: u32) -> bool {
        self.find(a) == self.find(b)
    }

    /// Set labels `0..set_count()`, numbered in the order of each set's smallest element (so the
    /// labelling does not depend on which element is the representative).
    pub fn labels(&mut self) -> Vec<u32> {
        let n = self.parent.len();
        let mut label_of_root = vec![u32::MAX; n];
        let mut labels = Vec::with_capacity(n);
        let mut next = 0u32;
        for x in 0..n as u32 {
            let r = self.find(x) as usize;
            if label_of_root[r] == u32::MAX {
                label_of_root[r] = next;
                next += 1;
            }
            labels.push(label_of_root[r]);
        }
        labels
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unions_and_labels() {
        let mut uf = UnionFind::new(6);
        assert_eq!(uf.set_count(), 6);
        assert!(uf.union(4, 2));
        assert!(uf.union(2, 5));
        assert!(!uf.union(5, 4));
        assert!(uf.union(0, 3));
        assert!(uf.same(4, 5) && !uf.same(0, 1));
        assert_eq!(uf.set_count(), 3);
        assert_eq!(uf.labels(), vec![0, 1, 2, 0, 2, 2]);
    }

    #[test]
    fn unions_merge_sets() {
        let mut uf = UnionFind::new(5);
        assert!(uf.union(0, 1));
        assert!(uf.union(3, 4));
        assert!(!uf.union(1, 0));
        assert!(uf.union(1, 4));
        assert_eq!(uf.find(0), uf.find(3));
        assert_ne!(uf.find(2), uf.find(0));
    }

    #[test]
    fn long_chain_is_one_set() {
        let n = 100_000;
        let mut uf = UnionFind::new(n);
        for i in 1..n as u32 {
            uf.union(i - 1, i);
        }
        assert_eq!(uf.set_count(), 1);
        assert!(uf.labels().iter().all(|&l| l == 0));
    }
}
