//! Nested dissection: a fill-reducing elimination order for the sparse Cholesky factor of
//! the step matrices (George 1973; the graph form of METIS's nested dissection without
//! its multilevel refinement).
//!
//! A mesh's matrix graph is planar-like: a level set of a breadth-first search from a
//! peripheral vertex splits it into two halves with a separator of about √n vertices.
//! Ordering both halves first (recursively) and the separator last keeps the factor's
//! fill near O(n log n), where minimum-degree orderings (AMD, faer's only built-in one)
//! fill about twice as much on large meshes: measured at 655k vertices, the two-ring step
//! matrix's factor has 270M entries under AMD and 137M under CHOLMOD's METIS-based
//! default (`docs/scale.md`).

/// Subgraphs at most this large are ordered by their breadth-first order (a
/// Cuthill–McKee-like band), not dissected further. Measured on the two-ring pattern of the
/// 164k icosphere (`nnz(L)`): 64 → 37.8M, 16 → 36.2M, 4 → 36.0M entries.
const LEAF: usize = 16;

/// A separator level must leave at least this share of the subgraph on either side; among
/// those levels the smallest is taken (the median level alone: 2 % more fill at 164k).
const BALANCE: f64 = 0.35;

/// Breadth-first searches tried per subgraph, each from the far end of the previous one;
/// the smallest separator wins. Two searches instead of one: 8 % less fill at 655k
/// (175.7M → 161.9M entries with the two settings above), for one more search per
/// subgraph.
const SEARCHES: usize = 2;

/// The symmetric adjacency (no self loops) of an `n × n` pattern given as its upper
/// triangle in CSC form, as CSR arrays.
fn adjacency(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> (Vec<usize>, Vec<u32>) {
    let mut degree = vec![0usize; n + 1];
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i != j {
                degree[i + 1] += 1;
                degree[j + 1] += 1;
            }
        }
    }
    for v in 0..n {
        degree[v + 1] += degree[v];
    }
    let offsets = degree;
    let mut fill = offsets.clone();
    let mut neighbours = vec![0u32; offsets[n]];
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i != j {
                neighbours[fill[i]] = j as u32;
                fill[i] += 1;
                neighbours[fill[j]] = i as u32;
                fill[j] += 1;
            }
        }
    }
    (offsets, neighbours)
}

/// Work state of the dissection: the graph, which subgraph each vertex belongs to, and
/// the breadth-first levels of the last search.
struct Dissection {
    offsets: Vec<usize>,
    neighbours: Vec<u32>,
    /// Subgraph label of each vertex; separators already placed carry `u32::MAX`.
    label: Vec<u32>,
    labels: u32,
    /// The search that last visited each vertex, and its level there.
    stamp: Vec<u32>,
    searches: u32,
    level: Vec<u32>,
    /// The order being built, filled from the back: separators take the last places.
    order: Vec<u32>,
    end: usize,
}

impl Dissection {
    /// Breadth-first search from `start` over the vertices labelled `label`; `queue`
    /// receives the vertices reached, in order, and `self.level` their levels.
    fn bfs(&mut self, start: u32, label: u32, queue: &mut Vec<u32>) {
        self.searches += 1;
        let search = self.searches;
        queue.clear();
        queue.push(start);
        self.stamp[start as usize] = search;
        self.level[start as usize] = 0;
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head] as usize;
            head += 1;
            let next = self.level[v] + 1;
            for &w in &self.neighbours[self.offsets[v]..self.offsets[v + 1]] {
                let w = w as usize;
                if self.label[w] == label && self.stamp[w] != search {
                    self.stamp[w] = search;
                    self.level[w] = next;
                    queue.push(w as u32);
                }
            }
        }
    }

    /// The vertices of `vertices` the last search did not reach.
    fn unreached(&self, vertices: &[u32]) -> Vec<u32> {
        let search = self.searches;
        vertices
            .iter()
            .copied()
            .filter(|&v| self.stamp[v as usize] != search)
            .collect()
    }

    /// `vertices` as a new subgraph (a fresh label).
    fn new_part(&mut self, vertices: Vec<u32>) -> (Vec<u32>, u32) {
        self.labels += 1;
        for &v in &vertices {
            self.label[v as usize] = self.labels;
        }
        (vertices, self.labels)
    }

    /// Place `vertices` in the last unfilled places of the order.
    fn place_last(&mut self, vertices: &[u32]) {
        let start = self.end - vertices.len();
        self.order[start..self.end].copy_from_slice(vertices);
        self.end = start;
        for &v in vertices {
            self.label[v as usize] = u32::MAX;
        }
    }

    /// Order the subgraph `(vertices, label)` into the back of the order.
    fn dissect(&mut self, vertices: Vec<u32>, label: u32) {
        let mut stack = vec![(vertices, label)];
        let mut queue = Vec::new();
        while let Some((vertices, label)) = stack.pop() {
            self.bfs(vertices[0], label, &mut queue);
            if queue.len() < vertices.len() {
                // Disconnected: the reached component and the rest need no separator.
                let rest = self.unreached(&vertices);
                let reached = std::mem::take(&mut queue);
                stack.push(self.new_part(rest));
                stack.push(self.new_part(reached));
                continue;
            }
            if vertices.len() <= LEAF {
                // Breadth-first order: a band.
                let leaf = std::mem::take(&mut queue);
                self.place_last(&leaf);
                queue = leaf;
                continue;
            }
            // A pseudo-peripheral start: the last vertex reached from any vertex.
            let far = *queue.last().expect("a non-empty subgraph");
            self.bfs(far, label, &mut queue);
            let mut best = self.split_by_level(&queue);
            for _ in 1..SEARCHES {
                let next = *queue.last().expect("a non-empty subgraph");
                self.bfs(next, label, &mut queue);
                let split = self.split_by_level(&queue);
                if split.1.len() < best.1.len() {
                    best = split;
                }
            }
            let (before, separator, after) = best;
            self.place_last(&separator);
            for part in [before, after] {
                if !part.is_empty() {
                    stack.push(self.new_part(part));
                }
            }
        }
    }

    /// The smallest level among those that leave at least [`BALANCE`] of the vertices on
    /// either side (the median level when none does).
    fn separator_level(&self, bfs: &[u32]) -> u32 {
        let n = bfs.len();
        let last = self.level[bfs[n - 1] as usize] as usize;
        let mut sizes = vec![0usize; last + 1];
        for &v in bfs {
            sizes[self.level[v as usize] as usize] += 1;
        }
        let least = ((BALANCE * n as f64) as usize).min(n / 2);
        let mut before = 0usize;
        let mut best: Option<(usize, u32)> = None;
        for (l, &size) in sizes.iter().enumerate() {
            let after = n - before - size;
            if before.min(after) >= least && best.is_none_or(|(s, _)| size < s) {
                best = Some((size, l as u32));
            }
            before += size;
        }
        best.map_or(self.level[bfs[n / 2] as usize], |(_, l)| l)
    }

    /// Split a connected subgraph, given in breadth-first order, at its separator level
    /// ([`Dissection::separator_level`]): (the vertices before that level, the level, the
    /// vertices after it).
    fn split_by_level(&self, bfs: &[u32]) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
        let middle = self.separator_level(bfs);
        let mut parts = (Vec::new(), Vec::new(), Vec::new());
        for &v in bfs {
            match self.level[v as usize].cmp(&middle) {
                std::cmp::Ordering::Less => parts.0.push(v),
                std::cmp::Ordering::Equal => parts.1.push(v),
                std::cmp::Ordering::Greater => parts.2.push(v),
            }
        }
        parts
    }
}

/// A nested-dissection elimination order of the `n × n` pattern given as its upper
/// triangle in CSC form: `(forward, inverse)` with `forward[k]` the row eliminated k-th
/// and `inverse[forward[k]] = k` (the convention of AMD and of faer's permutations).
pub fn nested_dissection(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> (Vec<usize>, Vec<usize>) {
    let (offsets, neighbours) = adjacency(n, col_ptr, row_idx);
    let mut d = Dissection {
        offsets,
        neighbours,
        label: vec![0; n],
        labels: 0,
        stamp: vec![0; n],
        searches: 0,
        level: vec![0; n],
        order: vec![0; n],
        end: n,
    };
    if n > 0 {
        d.dissect((0..n as u32).collect(), 0);
    }
    debug_assert_eq!(d.end, 0);
    let forward: Vec<usize> = d.order.iter().map(|&v| v as usize).collect();
    let mut inverse = vec![0usize; n];
    for (k, &v) in forward.iter().enumerate() {
        inverse[v] = k;
    }
    (forward, inverse)
}
