//! Neighbour search by a cell list: particles are binned into square cells of
//! half the kernel's support, so each particle looks only at the 5 x 5 cells
//! around its own (6.25 r^2 of candidates' area against 9 r^2 for cells of
//! the support: 31% fewer distance tests). Built in O(n); the per-particle
//! lists are filled in parallel.

/// For each particle, the indices of the others within `radius` (unordered).
pub struct Neighbours {
    /// Offsets into `list` (n + 1 entries).
    start: Vec<usize>,
    list: Vec<u32>,
    /// For each owner, the highest owner index in its list (its own if none).
    top: Vec<u32>,
}

impl Neighbours {
    /// The neighbours of particle `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.list[self.start[i]..self.start[i + 1]]
    }

    /// One past the highest index among the owners `lo..hi` and the owners
    /// in their lists (at least `hi`): the span a buffer of their pair sums
    /// must cover. Recorded by the search, so a pair loop run twice a step
    /// does not rescan the lists for it.
    pub fn reach(&self, lo: usize, hi: usize) -> usize {
        let hi = hi.min(self.top.len());
        self.top[lo.min(hi)..hi]
            .iter()
            .map(|&t| t as usize + 1)
            .max()
            .unwrap_or(0)
            .max(hi)
    }

    /// Total pairs counted from both sides.
    pub fn len(&self) -> usize {
        self.list.len()
    }

    /// Whether no particle has a neighbour.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Finds every pair closer than `radius` among positions (x, y), using
    /// `threads` workers: each particle lists all its neighbours.
    pub fn build(x: &[f64], y: &[f64], radius: f64, threads: usize) -> Self {
        Self::search(x, y, radius, threads, x.len(), false)
    }

    /// Each pair once, listed by its lower index, for the first `owners`
    /// particles only (the rest, such as ghosts, get empty lists but appear in
    /// the owners' lists): what a pair loop that gives each pair's share to
    /// both particles needs. Half the distance tests of [`Neighbours::build`],
    /// and each list is `build`'s with the lower indices left out, in the same
    /// order, so a loop that skipped those computes the same sums bit for bit.
    pub fn build_forward(x: &[f64], y: &[f64], radius: f64, threads: usize, owners: usize) -> Self {
        Self::search(x, y, radius, threads, owners.min(x.len()), true)
    }

    fn search(x: &[f64], y: &[f64], radius: f64, threads: usize, owners: usize, forward: bool) -> Self {
        let n = x.len();
        if n == 0 {
            return Neighbours {
                start: vec![0],
                list: Vec::new(),
                top: Vec::new(),
            };
        }
        let (x0, y0) = (
            x.iter().copied().fold(f64::INFINITY, f64::min),
            y.iter().copied().fold(f64::INFINITY, f64::min),
        );
        let (x1, y1) = (
            x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            y.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        // Cells of half the radius: a partner closer than the radius is at
        // most two cells away along each axis.
        const REACH: usize = 2;
        let side = radius / REACH as f64;
        let nx = (((x1 - x0) / side) as usize + 1).min(1 << 15);
        let ny = (((y1 - y0) / side) as usize + 1).min(1 << 15);
        let cell_of = |i: usize| {
            let cx = (((x[i] - x0) / side) as usize).min(nx - 1);
            let cy = (((y[i] - y0) / side) as usize).min(ny - 1);
            (cx, cy)
        };
        // Counting sort of the particles by cell.
        let mut count = vec![0usize; nx * ny + 1];
        for i in 0..n {
            let (cx, cy) = cell_of(i);
            count[cy * nx + cx + 1] += 1;
        }
        for c in 1..count.len() {
            count[c] += count[c - 1];
        }
        let mut fill = count.clone();
        let mut sorted = vec![0u32; n];
        for i in 0..n {
            let (cx, cy) = cell_of(i);
            let c = cy * nx + cx;
            sorted[fill[c]] = i as u32;
            fill[c] += 1;
        }
        // The positions in cell order, so a cell's candidates are read from
        // contiguous memory.
        let xs: Vec<f64> = sorted.iter().map(|&j| x[j as usize]).collect();
        let ys: Vec<f64> = sorted.iter().map(|&j| y[j as usize]).collect();
        let r2 = radius * radius;
        // Each cell's highest index, its last entry (the sort is stable), or
        // 0 if it is empty: a table, since most cells of half the radius hold
        // one or two particles and a test for an empty cell mispredicts.
        let cell_top: Vec<u32> = if forward {
            count
                .windows(2)
                .map(|w| if w[1] > w[0] { sorted[w[1] - 1] } else { 0 })
                .collect()
        } else {
            Vec::new()
        };
        let find = |i: usize, out: &mut Vec<u32>| {
            let (cx, cy) = cell_of(i);
            let (xi, yi) = (x[i], y[i]);
            // The five cells of a row are consecutive in cell order, so a
            // row's candidates are one contiguous run, scanned in the cells'
            // order and, within a cell, in increasing index (the counting
            // sort is stable): the lists come out in the same order as cell
            // by cell, with a fifth of the short loops whose exits mispredict.
            let (first, last) = (cx.saturating_sub(REACH), (cx + REACH).min(nx - 1));
            for row in (cy.saturating_sub(REACH)..=(cy + REACH).min(ny - 1)).map(|cy| cy * nx) {
                let (lo, hi) = (count[row + first], count[row + last + 1]);
                if forward {
                    // A row whose highest index is at most i (most of the row
                    // under i) has no forward partner.
                    let top = cell_top[row + first..=row + last].iter().copied().max().unwrap_or(0);
                    if top as usize <= i {
                        continue;
                    }
                }
                // Every candidate is written and the count advances only for
                // a hit: about a third are, in no pattern a branch predictor
                // can learn, so a conditional push mispredicts. Forward lists
                // keep only the partners past i.
                let len = out.len();
                out.resize(len + (hi - lo), 0);
                let slots = &mut out[len..];
                let mut kept = 0;
                for ((&j, &xj), &yj) in sorted[lo..hi].iter().zip(&xs[lo..hi]).zip(&ys[lo..hi]) {
                    let (ddx, ddy) = (xi - xj, yi - yj);
                    let partner = if forward { j as usize > i } else { j as usize != i };
                    slots[kept] = j;
                    kept += usize::from((ddx * ddx + ddy * ddy < r2) & partner);
                }
                out.truncate(len + kept);
            }
        };
        let threads = crate::threads::clamp(threads);
        let per = owners.div_ceil(threads).max(1);
        let part = |t: usize| {
            let (lo, hi) = ((t * per).min(owners), ((t + 1) * per).min(owners));
            let mut lens = Vec::with_capacity(hi.saturating_sub(lo));
            let mut tops = Vec::with_capacity(hi.saturating_sub(lo));
            let mut list = Vec::new();
            for i in lo..hi {
                let before = list.len();
                find(i, &mut list);
                lens.push(list.len() - before);
                let owned = list[before..].iter().filter(|&&j| (j as usize) < owners);
                tops.push(owned.copied().max().unwrap_or(0).max(i as u32));
            }
            (lens, tops, list)
        };
        // The calling thread searches the first part itself: one spawn fewer.
        let parts: Vec<(Vec<usize>, Vec<u32>, Vec<u32>)> = crate::threads::map(threads, threads, part);
        // The first part's list becomes the whole list, with room for the
        // others: only their pairs are copied, and nothing is reallocated.
        let total: usize = parts.iter().map(|(_, _, part)| part.len()).sum();
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        let mut list = Vec::new();
        let mut top = Vec::with_capacity(owners);
        for (lens, tops, part) in parts {
            top.extend(tops);
            for l in lens {
                start.push(start[start.len() - 1] + l);
            }
            if list.is_empty() {
                list = part;
                list.reserve_exact(total - list.len());
            } else {
                list.extend_from_slice(&part);
            }
        }
        // The particles beyond the owners have no list.
        start.resize(n + 1, list.len());
        Neighbours { start, list, top }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cell_list_finds_exactly_the_pairs_a_brute_force_search_finds() {
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 1500;
        let x: Vec<f64> = (0..n).map(|_| next() * 0.05).collect();
        let y: Vec<f64> = (0..n).map(|_| next() * 0.02 - 0.01).collect();
        let radius = 1.7e-3;
        for threads in [1, 3] {
            let nb = Neighbours::build(&x, &y, radius, threads);
            for i in 0..n {
                let mut got: Vec<u32> = nb.of(i).to_vec();
                got.sort_unstable();
                let want: Vec<u32> = (0..n)
                    .filter(|&j| j != i && (x[i] - x[j]).powi(2) + (y[i] - y[j]).powi(2) < radius * radius)
                    .map(|j| j as u32)
                    .collect();
                assert_eq!(got, want, "particle {i}");
            }
        }
        assert!(Neighbours::build(&[], &[], 1.0, 2).is_empty());
        // The forward lists: build's lists for the owners, lower indices left
        // out, in the same order; none beyond the owners.
        let owners = 1100;
        let full = Neighbours::build(&x, &y, radius, 1);
        for threads in [1, 3] {
            let fwd = Neighbours::build_forward(&x, &y, radius, threads, owners);
            for i in 0..n {
                let want: Vec<u32> = if i < owners {
                    full.of(i).iter().copied().filter(|&j| j as usize > i).collect()
                } else {
                    vec![]
                };
                assert_eq!(fwd.of(i), &want[..], "particle {i}");
            }
            // The reach of a block of owners: one past its highest member
            // and highest owner partner.
            for (lo, hi) in [(0, 1), (0, 300), (250, 700), (1000, 1100), (1099, 1100)] {
                let want = (lo..hi)
                    .flat_map(|i| fwd.of(i).iter().map(|&j| j as usize).filter(|&j| j < owners))
                    .max()
                    .map_or(hi, |j| (j + 1).max(hi));
                assert_eq!(fwd.reach(lo, hi), want, "block {lo}..{hi}");
            }
        }
    }
}
