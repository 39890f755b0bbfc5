//! Wall-clock deadlines: the one place a deadline becomes a solver's time limit (Z3's
//! `timeout` in whole milliseconds, HiGHS' `time_limit` in seconds), and the near-deadline
//! rule that tells a solver's `unknown` at the deadline from a solver failure.

use std::time::{Duration, Instant};

/// A deadline, or none (`None`: no limit). A thin type over `Option<Instant>`, the form
/// the engines pass around.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Deadline(pub Option<Instant>);

/// How close to the deadline a solver's `unknown` counts as the deadline's: Z3's
/// `timeout` is whole milliseconds, rounded down from the time left, so it can give up
/// just before the deadline itself (read as a solver failure, that made runs end in
/// "solver-unknown: canceled").
pub const NEAR: Duration = Duration::from_millis(50);

impl Deadline {
    /// The time left (zero once passed), `None` without a deadline.
    pub fn left(self) -> Option<Duration> {
        self.0.map(|d| d.saturating_duration_since(Instant::now()))
    }

    /// Whether the deadline has passed.
    pub fn passed(self) -> bool {
        self.0.is_some_and(|d| Instant::now() >= d)
    }

    /// Whether the deadline is within [`NEAR`] (an `unknown` now is the deadline's).
    pub fn near(self) -> bool {
        self.0.is_some_and(|d| Instant::now() + NEAR >= d)
    }

    /// Z3's `timeout` parameter: the time left in whole milliseconds, at least 1.
    pub fn z3_ms(self) -> Option<u32> {
        self.left().map(z3_ms)
    }

    /// HiGHS' `time_limit` option: the time left in seconds, at least 1 ms.
    pub fn highs_seconds(self) -> Option<f64> {
        self.left().map(|l| l.as_secs_f64().max(1e-3))
    }
}

/// A duration as Z3's `timeout` parameter: whole milliseconds, clamped to `1..=u32::MAX`.
pub fn z3_ms(limit: Duration) -> u32 {
    limit.as_millis().clamp(1, u32::MAX as u128) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_clamped_and_rounded_the_solvers_way() {
        assert_eq!(z3_ms(Duration::ZERO), 1);
        assert_eq!(z3_ms(Duration::from_micros(2_500)), 2);
        assert_eq!(z3_ms(Duration::from_secs(10_000_000)), u32::MAX);
        let past = Deadline(Some(Instant::now()));
        assert!(past.passed() && past.near());
        assert_eq!(past.z3_ms(), Some(1));
        assert_eq!(past.highs_seconds(), Some(1e-3));
        let none = Deadline(None);
        assert!(!none.passed() && !none.near());
        assert_eq!(none.z3_ms(), None);
        let later = Deadline(Some(Instant::now() + Duration::from_secs(60)));
        assert!(!later.near());
        assert!(later.z3_ms().unwrap() > 59_000);
    }
}
