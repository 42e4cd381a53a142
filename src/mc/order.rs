//! Order statistics of large samples: the values at a few ranks (band edges
//! and their Monte Carlo error neighbours) without sorting everything.
//!
//! For large samples, the Floyd-Rivest idea in one pass: a sorted strided
//! subsample brackets each cluster of wanted ranks between two values chosen
//! with a wide margin; one pass over the data counts what lies below each
//! bracket and copies what lies inside; sorting the small brackets gives the
//! ranks. A bracket that misses its ranks (probability about 1e-4 each, or any
//! NaN in the data) falls back to recursive selection, so the answer is always
//! exact: the same values a full sort would put at those ranks.

/// Below this many values, recursive selection is used directly.
const FILTER_FROM: usize = 1 << 16;
/// The subsample's size.
const SUBSAMPLE: usize = 1 << 14;
/// Ranks closer than this share one bracket.
const CLUSTER_GAP: usize = 4096;

/// The values at `ranks` (ascending, unique, each < data.len()) of `data` as
/// a full sort by `f64::total_cmp` would order it. `data` is reordered.
pub(super) fn order_statistics(data: &mut [f64], ranks: &[usize]) -> Vec<f64> {
    // A fold, not `any`: without the early exit the scan vectorises.
    if data.len() >= FILTER_FROM && !data.iter().fold(false, |nan, v| nan | v.is_nan()) {
        if let Some(v) = filtered(data, ranks) {
            return v;
        }
    }
    select_ranks(data, ranks);
    ranks.iter().map(|&r| data[r]).collect()
}

/// The bracket-and-filter pass; None if a bracket missed its ranks. With AVX2
/// (checked at run time) the counts compare four 64-bit keys at once.
fn filtered(data: &[f64], ranks: &[usize]) -> Option<Vec<f64>> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { filtered_avx2(data, ranks) };
        }
    }
    filtered_body(data, ranks)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn filtered_avx2(data: &[f64], ranks: &[usize]) -> Option<Vec<f64>> {
    filtered_body(data, ranks)
}

#[inline(always)]
fn filtered_body(data: &[f64], ranks: &[usize]) -> Option<Vec<f64>> {
    let n = data.len();
    let stride = n / SUBSAMPLE;
    let mut sub: Vec<f64> = data.iter().step_by(stride).copied().collect();
    sub.sort_unstable_by(f64::total_cmp);
    let m = sub.len();
    // Clusters of ranks: (first rank index, last rank index) into `ranks`.
    let mut clusters: Vec<(usize, usize)> = Vec::new();
    for (i, &r) in ranks.iter().enumerate() {
        match clusters.last_mut() {
            Some((_, last)) if r - ranks[*last] < CLUSTER_GAP => *last = i,
            _ => clusters.push((i, i)),
        }
    }
    // Each bracket: values [a, b] whose ranks should enclose the cluster's.
    let brackets: Vec<(f64, f64)> = clusters
        .iter()
        .map(|&(i, j)| {
            let at = |r: usize, side: f64| {
                let q = (r as f64 + 0.5) / n as f64;
                let sd = (m as f64 * q * (1.0 - q)).sqrt();
                let idx = q * m as f64 + side * (4.0 * sd + 8.0);
                if idx < 0.0 {
                    f64::NEG_INFINITY
                } else if idx >= (m - 1) as f64 {
                    f64::INFINITY
                } else {
                    sub[idx as usize]
                }
            };
            (at(ranks[i], -1.0), at(ranks[j], 1.0))
        })
        .collect();
    // Block by block, so each block is read from L1 once per bracket. The
    // comparisons are on the integers that order like `f64::total_cmp` (the
    // order the final selection uses), which makes membership one unsigned
    // comparison. A value lands inside a bracket only a few times in a hundred,
    // so the copy branches rarely. (A branch-free copy that writes every value
    // and advances on membership runs three times slower: its length is a
    // serial dependency.)
    const BLOCK: usize = 4096;
    let keys: Vec<(i64, u64)> = brackets
        .iter()
        .map(|&(a, b)| {
            (
                total_order_key(a),
                total_order_key(b).wrapping_sub(total_order_key(a)) as u64,
            )
        })
        .collect();
    let mut below = vec![0usize; brackets.len()];
    let mut inside: Vec<Vec<f64>> = brackets.iter().map(|_| Vec::with_capacity(4 * BLOCK)).collect();
    for block in data.chunks(BLOCK) {
        for ((&(low, span), w), count) in keys.iter().zip(inside.iter_mut()).zip(below.iter_mut()) {
            let inside = |x: f64| (total_order_key(x).wrapping_sub(low) as u64) <= span;
            // Eight at a time: the keys, the count and an "any inside" flag
            // vectorise, and only a group that holds a member is scanned again.
            let groups = block.chunks_exact(8);
            let tail = groups.remainder();
            let mut n_below = 0usize;
            for g in groups {
                let mut any = false;
                for &x in g {
                    n_below += usize::from(total_order_key(x) < low);
                    any |= inside(x);
                }
                if any {
                    w.extend(g.iter().copied().filter(|&x| inside(x)));
                }
            }
            for &x in tail {
                n_below += usize::from(total_order_key(x) < low);
                if inside(x) {
                    w.push(x);
                }
            }
            *count += n_below;
        }
    }
    let mut out = vec![0.0; ranks.len()];
    for (c, &(i, j)) in clusters.iter().enumerate() {
        let w = &mut inside[c];
        if below[c] > ranks[i] || below[c] + w.len() <= ranks[j] {
            return None;
        }
        // Only the cluster's few ranks are needed, not the bracket in order.
        let local: Vec<usize> = ranks[i..=j].iter().map(|&r| r - below[c]).collect();
        select_ranks(w, &local);
        for (o, &r) in out[i..=j].iter_mut().zip(&local) {
            *o = w[r];
        }
    }
    Some(out)
}

/// An integer that orders as [`f64::total_cmp`] orders `x`: the bits for a
/// positive sign, all but the sign flipped for a negative one.
#[inline(always)]
fn total_order_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    bits ^ (((bits >> 63) as u64) >> 1) as i64
}

/// Puts the order statistics at `ranks` (ascending, unique) in place: select
/// the middle rank, then recurse into each side with the ranks that fall there,
/// so k ranks cost O(n log k) rather than k passes over the data.
pub(super) fn select_ranks(data: &mut [f64], ranks: &[usize]) {
    let ranks: Vec<usize> = ranks.iter().copied().filter(|&r| r < data.len()).collect();
    multiselect(data, &ranks, 0);
}

fn multiselect(data: &mut [f64], ranks: &[usize], offset: usize) {
    if ranks.is_empty() || data.is_empty() {
        return;
    }
    let span = ranks[ranks.len() - 1] - ranks[0];
    if ranks.len() > 2 && span < 1024 {
        // A tight cluster: isolate its window and sort it.
        let (lo, hi) = (ranks[0] - offset, ranks[ranks.len() - 1] - offset);
        data.select_nth_unstable_by(lo, f64::total_cmp);
        let rest = &mut data[lo + 1..];
        rest.select_nth_unstable_by(hi - lo - 1, f64::total_cmp);
        rest[..hi - lo - 1].sort_unstable_by(f64::total_cmp);
        return;
    }
    let mid = ranks.len() / 2;
    let r = ranks[mid] - offset;
    data.select_nth_unstable_by(r, f64::total_cmp);
    let (left, right) = data.split_at_mut(r);
    multiselect(left, &ranks[..mid], offset);
    multiselect(&mut right[1..], &ranks[mid + 1..], offset + r + 1);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize, distinct: u64) -> Vec<f64> {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        (0..n)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                ((state >> 11) % distinct) as f64
            })
            .collect()
    }

    #[test]
    fn the_selected_ranks_equal_a_full_sort() {
        // Clusters (band edges and their MC-error neighbours), a lone rank, both
        // ends and heavy duplication, below and above the filter's threshold.
        for (n, distinct) in [(100_003, 50_000), (1_000_003, 1 << 40), (300_000, 7)] {
            let d = data(n, distinct);
            let mut sorted = d.clone();
            sorted.sort_unstable_by(f64::total_cmp);
            let ranks = [
                0,
                1,
                2490,
                2500,
                2510,
                2511,
                50_000,
                50_001,
                50_150,
                97_400,
                97_500,
                97_650,
                n - 1,
            ];
            let mut work = d.clone();
            let v = order_statistics(&mut work, &ranks);
            let mut work = d.clone();
            select_ranks(&mut work, &ranks);
            for (k, &r) in ranks.iter().enumerate() {
                assert_eq!(v[k], sorted[r], "n {n}, rank {r}");
                assert_eq!(work[r], sorted[r], "n {n}, rank {r}");
            }
        }
    }

    #[test]
    fn many_separate_clusters_of_ranks_stay_exact() {
        // Nine clusters of ranks far apart, so nine brackets in one pass.
        let n = 1_000_003;
        let d = data(n, 1 << 40);
        let mut sorted = d.clone();
        sorted.sort_unstable_by(f64::total_cmp);
        let ranks: Vec<usize> = (1..=9).flat_map(|i| [i * 100_000 - 7, i * 100_000 + 3]).collect();
        let mut work = d.clone();
        let v = order_statistics(&mut work, &ranks);
        for (k, &r) in ranks.iter().enumerate() {
            assert_eq!(v[k], sorted[r], "rank {r}");
        }
        assert!(filtered(&d, &ranks).is_some(), "the filter, not the fallback, answered");
    }

    #[test]
    fn signed_zeros_are_ordered_as_total_cmp_orders_them() {
        // -0 == +0 for `<`, but a full sort by total_cmp puts every -0 first:
        // with bracket edges at the zeros, no zero of either sign may be
        // dropped or counted twice.
        let n = 400_000;
        let d: Vec<f64> = data(n, 5)
            .into_iter()
            .map(|v| [-0.0, 0.0, 1.0, -1.0, 0.0][v as usize])
            .collect();
        let mut sorted = d.clone();
        sorted.sort_unstable_by(f64::total_cmp);
        let first_pos_zero = sorted.iter().position(|v| v.to_bits() == 0).unwrap();
        let ranks = [first_pos_zero - 1, first_pos_zero, 200_000, 390_000];
        let mut work = d.clone();
        let v = order_statistics(&mut work, &ranks);
        for (k, &r) in ranks.iter().enumerate() {
            assert_eq!(v[k].to_bits(), sorted[r].to_bits(), "rank {r}");
        }
        assert!(filtered(&d, &ranks).is_some(), "the filter, not the fallback, answered");
        assert!(total_order_key(-0.0) < total_order_key(0.0));
        assert!(total_order_key(-1.0) < total_order_key(-0.5));
        assert!(total_order_key(f64::NEG_INFINITY) < total_order_key(-f64::MAX));
        assert!(total_order_key(f64::MAX) < total_order_key(f64::INFINITY));
    }

    #[test]
    fn infinities_and_sorted_or_reversed_input_stay_exact() {
        // Never-stopping samples are +inf; an ordered input defeats the
        // subsample's randomness assumption only in speed, never in the answer.
        let n = 200_000;
        let mut d = data(n, 1 << 30);
        for v in d.iter_mut().step_by(10) {
            *v = f64::INFINITY;
        }
        let ranks = [5_000, 5_010, 100_000, 195_000, 199_999];
        for order in 0..3 {
            let mut x = d.clone();
            if order == 1 {
                x.sort_unstable_by(f64::total_cmp);
            } else if order == 2 {
                x.sort_unstable_by(|a, b| b.total_cmp(a));
            }
            let mut sorted = x.clone();
            sorted.sort_unstable_by(f64::total_cmp);
            let v = order_statistics(&mut x, &ranks);
            for (k, &r) in ranks.iter().enumerate() {
                assert_eq!(v[k], sorted[r], "order {order}, rank {r}");
            }
        }
    }
}
