//! The effort term: `l1`/`linf` exactly, `l2sq` by tangent cuts refined at the plans.

use super::*;

/// `a ≥ u` (`pos`) or `a ≥ −u`.
pub(super) fn ge(enc: &Encoder, a: usize, u: usize, pos: bool) -> Bool {
    let mut e = Lin::var(a);
    e.add_scaled(&Lin::var(u), &if pos { -Rat::one() } else { Rat::one() });
    enc.compare(&e, false)
}

/// The tangent cut `s ≥ 2·p·u − p²` of `s ≥ u²` at `p`.
pub(super) fn tangent(enc: &Encoder, u: usize, s: usize, at: &Rat) -> Bool {
    let mut e = Lin::var(s);
    e.add_scaled(&Lin::var(u), &(-Rat::from_integer(2.into()) * at));
    e.constant += at * at;
    enc.compare(&e, false)
}
impl<'p> Synth<'p> {
    pub(super) fn refine_effort(&mut self, plan: &Sequence) {
        let cuts: Vec<Bool> = self
            .squares
            .iter()
            .enumerate()
            .map(|(k, &(u, s))| {
                let m = self.p.leader_inputs.len();
                tangent(&self.enc, u, s, &plan[k / m][k % m])
            })
            .collect();
        for c in cuts {
            self.opt.assert(&c);
            self.effort_facts.push(c.clone());
            self.facts.push(c);
        }
    }
}
