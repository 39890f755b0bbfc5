//! Windows by blocks (van Herk; Gil and Werman): every window `[s, s + len − 1]` of one
//! operand, at every `s`, from `O(1)` joins each. The MILP encoding uses it for wide
//! temporal windows met at many times (nested `F`/`G`), where the windows' parts one by
//! one would cost `O(len)` rows each: its indicators and its robustness. (Z3's terms
//! built this way were measured and not kept: docs/DECISIONS.md "Wide windows by blocks
//! in the MILP encoding, not in Z3's".)

/// A window's parts and how two join, for [`by_blocks`] (an encoder's indicators or
/// robustness), with the suffixes and prefixes built so far.
pub trait Blocks {
    /// One part: a time's operand, or a join of parts.
    type Part: Clone;
    /// The suffix (`prefix = false`) or prefix from or up to `u`, when built.
    fn built(&self, u: usize, prefix: bool) -> Option<Self::Part>;
    /// Keeps the suffix or prefix at `u`.
    fn keep(&mut self, u: usize, prefix: bool, part: Self::Part);
    /// The window's operand at `u`.
    fn at(&mut self, u: usize) -> Self::Part;
    /// The two parts joined (`a` first in time): associative, as `∧`, `∨`, `min`, `max`.
    fn join(&mut self, a: Self::Part, b: Self::Part) -> Self::Part;
}

/// The window `[s, s + len − 1]` by blocks of `len` steps aligned at `base` (van Herk,
/// Gil and Werman): the suffix of its block from `s` joined with the prefix of the next
/// block up to the window's end, each suffix and prefix one pairwise join on the one
/// before, shared by every window that meets it. So a node's windows at every time cost
/// `O(1)` joins each, where each would hold `len` parts.
pub fn by_blocks<B: Blocks>(b: &mut B, s: usize, base: usize, len: usize) -> B::Part {
    let start = base + (s - base) / len * len;
    let suffix = match b.built(s, false) {
        Some(x) => x,
        None => {
            let end = start + len - 1;
            let mut acc = b.at(end);
            b.keep(end, false, acc.clone());
            for u in (start..end).rev() {
                let x = b.at(u);
                acc = b.join(x, acc);
                b.keep(u, false, acc.clone());
            }
            // (the block's suffixes are built down to its start, `s` among them)
            b.built(s, false).unwrap_or(acc)
        }
    };
    if s == start {
        return suffix;
    }
    let (next, last) = (start + len, s + len - 1);
    let mut acc = match b.built(next, true) {
        Some(x) => x,
        None => {
            let x = b.at(next);
            b.keep(next, true, x.clone());
            x
        }
    };
    for u in next + 1..=last {
        acc = match b.built(u, true) {
            Some(x) => x,
            None => {
                let x = b.at(u);
                let joined = b.join(acc, x);
                b.keep(u, true, joined.clone());
                joined
            }
        };
    }
    b.join(suffix, acc)
}

#[cfg(test)]
mod tests {
    use super::{by_blocks, Blocks};
    use std::collections::HashMap;

    /// The minimum of `xs` over windows, counting joins.
    struct Min<'a> {
        xs: &'a [i64],
        kept: HashMap<(usize, bool), i64>,
        joins: usize,
    }

    impl Blocks for Min<'_> {
        type Part = i64;
        fn built(&self, u: usize, prefix: bool) -> Option<i64> {
            self.kept.get(&(u, prefix)).copied()
        }
        fn keep(&mut self, u: usize, prefix: bool, part: i64) {
            self.kept.insert((u, prefix), part);
        }
        fn at(&mut self, u: usize) -> i64 {
            self.xs[u]
        }
        fn join(&mut self, a: i64, b: i64) -> i64 {
            self.joins += 1;
            a.min(b)
        }
    }

    #[test]
    fn every_window_is_its_minimum_in_linear_joins() {
        let xs: Vec<i64> = (0..400).map(|i: i64| (i * 7919 + 13) % 101 - 50).collect();
        for (base, len) in [(0, 1), (0, 2), (3, 7), (5, 50), (0, 199)] {
            let mut b = Min {
                xs: &xs,
                kept: HashMap::new(),
                joins: 0,
            };
            let times: Vec<usize> = (base..xs.len() - len + 1).collect();
            for &s in &times {
                let want = *xs[s..s + len].iter().min().unwrap();
                assert_eq!(
                    by_blocks(&mut b, s, base, len),
                    want,
                    "window at {s} of {len}"
                );
            }
            // each time: its suffix, its prefix and one join, with the chains of the
            // first and last blocks (flat windows would take `len − 1` joins each)
            assert!(
                b.joins <= 3 * times.len() + 4 * len,
                "{} joins for {} windows",
                b.joins,
                times.len()
            );
        }
    }
}
