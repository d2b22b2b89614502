//! Disjoint sets with path halving and union by size.

/// A union–find structure over `0..n`.
#[derive(Clone, Debug)]
pub struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    /// `n` singleton sets.
    pub fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    /// Make it `n` singleton sets again, reusing its buffers (for many small structures
    /// built one after the other).
    pub fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..n as u32);
        self.size.clear();
        self.size.resize(n, 1);
    }

    /// Number of sets.
    pub fn count_sets(&mut self) -> usize {
        (0..self.parent.len())
            .filter(|&x| self.find(x) == x)
            .count()
    }

    /// The set of each of `elements`, numbered 0, 1, … in order of first appearance.
    pub fn numbered_sets(&mut self, elements: impl IntoIterator<Item = usize>) -> Vec<usize> {
        let mut number_of_root = vec![usize::MAX; self.parent.len()];
        let mut next = 0;
        elements
            .into_iter()
            .map(|x| {
                let r = self.find(x);
                if number_of_root[r] == usize::MAX {
                    number_of_root[r] = next;
                    next += 1;
                }
                number_of_root[r]
            })
            .collect()
    }

    /// Representative of the set holding `x`.
    pub fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] as usize != x {
            let p = self.parent[x] as usize;
            self.parent[x] = self.parent[p];
            x = self.parent[x] as usize;
        }
        x
    }

    /// Merge the sets of `a` and `b`; true if they were different.
    pub fn union(&mut self, a: usize, b: usize) -> bool {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        if self.size[ra] < self.size[rb] {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb] = ra as u32;
        self.size[ra] += self.size[rb];
        true
    }
}
