//! Seeded random initial candidates (`--samples`, `--seed`).

use super::*;

/// SplitMix64: a tiny, stable, seeded generator (the same samples on every platform).
pub(crate) struct SplitMix(u64);

impl SplitMix {
    /// The generator seeded with `seed`.
    pub(crate) fn new(seed: u64) -> SplitMix {
        SplitMix(seed)
    }
    /// The next number.
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}
impl<'p> Cegis<'p> {
    /// Seeded random follower sequences from a rational grid of `U_F` (9 points per axis).
    pub fn samples(&self) -> Vec<Sequence> {
        let p = self.p;
        let mut rng = SplitMix(self.seed);
        let mut out = Vec::new();
        let mut tries = 0;
        while out.len() < self.samples && tries < 100 * (self.samples + 1) {
            tries += 1;
            let seq: Sequence = (0..p.horizon)
                .map(|_| {
                    (0..p.follower_inputs.len())
                        .map(|j| {
                            let lo = p.follower_set.lower[j].clone().unwrap_or_else(Rat::zero);
                            let hi = p.follower_set.upper[j].clone().unwrap_or_else(Rat::zero);
                            let k = Rat::from_integer(((rng.next() % 9) as i64).into());
                            &lo + (&hi - &lo) * k / Rat::from_integer(8.into())
                        })
                        .collect()
                })
                .collect();
            if dynamics::input_violation(&p.follower_set, &seq).is_none() {
                out.push(seq);
            }
        }
        out
    }
}
