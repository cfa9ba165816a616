//! The trial's clock: integer physics steps, and each periodic task due on the steps
//! where its period's multiples fall.
//!
//! Task `k`'s event is due at the first step `i` with `i · dt ≥ k · period`, computed
//! from `k` directly (no accumulated floats): `i = ⌈k · period / dt − ε⌉`, with `ε`
//! absorbing the representation error of `period / dt` (1e-6 of a step). Periods that
//! are whole multiples of `dt` fall exactly on their steps.

/// Absorbs the representation error of `period / dt`, in steps.
const EPSILON_STEPS: f64 = 1e-6;

/// A task running every `period_s` seconds on a clock of `dt_s` steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Every {
    steps_per_event: f64,
    next_event: u64,
    next_step: u64,
}

impl Every {
    /// A task first due at step 0, then every `period_s` (both seconds, `dt_s > 0`).
    pub fn new(period_s: f64, dt_s: f64) -> Self {
        Self {
            steps_per_event: period_s / dt_s,
            next_event: 0,
            next_step: 0,
        }
    }

    /// Whether the task is due at `step`; if so, schedules its next event.
    pub fn due(&mut self, step: u64) -> bool {
        if step < self.next_step {
            return false;
        }
        self.next_event += 1;
        self.next_step = steps_until(self.next_event as f64 * self.steps_per_event);
        true
    }
}

/// The first whole step at or after `steps` (less the tolerance).
pub fn steps_until(steps: f64) -> u64 {
    (steps - EPSILON_STEPS).ceil().max(0.0) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn due_steps(period_s: f64, dt_s: f64, steps: u64) -> Vec<u64> {
        let mut every = Every::new(period_s, dt_s);
        (0..steps).filter(|i| every.due(*i)).collect()
    }

    #[test]
    fn a_period_that_is_a_multiple_of_the_step_falls_exactly_on_its_steps() {
        assert_eq!(due_steps(0.08, 0.01, 33), [0, 8, 16, 24, 32]);
        assert_eq!(due_steps(0.05, 0.01, 21), [0, 5, 10, 15, 20]);
    }

    #[test]
    fn a_period_between_steps_fires_at_the_first_step_after_each_multiple() {
        // 15 Hz on 10 ms: 0, 66.7, 133.3, 200 ms → steps 0, 7, 14, 20.
        assert_eq!(due_steps(1.0 / 15.0, 0.01, 21), [0, 7, 14, 20]);
    }

    #[test]
    fn ten_thousand_periods_do_not_drift() {
        let mut every = Every::new(0.1, 0.01);
        let fired = (0..100_001).filter(|i| every.due(*i)).count();
        assert_eq!(fired, 10_001);
        assert_eq!(steps_until(30.0 / 0.01), 3000);
    }
}
