//! Seed 001 §3.5, fusion and rejection over time: the consistency-over-time constraint.
//!
//! Hypotheses are kept as the door's position in the odometry frame, which is what
//! "shifting every stored estimate by the last local motion of the robot" amounts to:
//! seen from the base they move exactly as dead reckoning says. Each new hypothesis is
//! fused with a stored one nearby by their probability-weighted average; every stored
//! hypothesis then loses probability, those that the frame did not confirm although they
//! were in view more strongly. Hypotheses from a shelf or background lines that match
//! the door's image from one place do not stay put in the odometry frame as the robot
//! moves, so they are not confirmed and fade.

use doorsim_msgs::Point2;

/// The fusion and decay constants of §3.5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemporalConfig {
    /// A new hypothesis fuses with a stored one this close, metres …
    pub gate_m: f64,
    /// … plus this fraction of the distance from the camera.
    pub gate_fraction: f64,
    /// Probability kept per frame by a stored hypothesis the frame confirmed.
    pub decay_fused: f64,
    /// Probability kept per frame by one out of view: an old hypothesis the camera no
    /// longer looks at must not outweigh the one it follows for ever. (The initial search,
    /// which fuses looks in different directions, keeps them: 1.)
    pub decay_out_of_view: f64,
    /// Probability kept per frame by one in view that the frame did not confirm.
    pub decay_unfused: f64,
    /// Hypotheses below this probability are dropped.
    pub min_p: f64,
    /// At most this many are kept (the most probable).
    pub max_hypotheses: usize,
}

impl Default for TemporalConfig {
    fn default() -> Self {
        Self {
            gate_m: 0.08,
            gate_fraction: 0.04,
            decay_fused: 0.85,
            decay_out_of_view: 0.85,
            decay_unfused: 0.5,
            min_p: 0.2,
            max_hypotheses: 12,
        }
    }
}

/// A door-position hypothesis kept over time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedHypothesis {
    /// The opening's centre (the model object), odometry frame, metres.
    pub centre_in_odom: Point2,
    /// Its probability: the decayed sum of the `P(fin)` fused into it.
    pub p: f64,
    /// How many frames confirmed it.
    pub confirmations: u32,
}

/// The stored hypotheses.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tracker {
    hypotheses: Vec<TrackedHypothesis>,
}

impl Tracker {
    /// Integrates one frame's hypotheses (`(centre_in_odom, P(fin))`), seen from
    /// `camera_in_odom`; `in_view` tells whether a stored centre was in the image.
    pub fn update(
        &mut self,
        new: &[(Point2, f64)],
        camera_in_odom: Point2,
        in_view: impl Fn(Point2) -> bool,
        cfg: &TemporalConfig,
    ) {
        let mut confirmed = vec![false; self.hypotheses.len()];
        for &(centre, p) in new {
            let gate = cfg.gate_m + cfg.gate_fraction * centre.distance(camera_in_odom);
            let nearest = self
                .hypotheses
                .iter()
                .enumerate()
                .map(|(i, h)| (i, h.centre_in_odom.distance(centre)))
                .filter(|&(_, d)| d < gate)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match nearest {
                Some((i, _)) => {
                    let h = &mut self.hypotheses[i];
                    let total = h.p + p;
                    h.centre_in_odom =
                        h.centre_in_odom + (centre - h.centre_in_odom).scale(p / total);
                    h.p = total;
                    if let Some(c) = confirmed.get_mut(i) {
                        if !*c {
                            h.confirmations += 1;
                        }
                        *c = true;
                    }
                }
                None => self.hypotheses.push(TrackedHypothesis {
                    centre_in_odom: centre,
                    p,
                    confirmations: 1,
                }),
            }
        }
        for (i, h) in self.hypotheses.iter_mut().enumerate() {
            let is_new = i >= confirmed.len();
            h.p *= if is_new || confirmed.get(i).copied().unwrap_or(false) {
                cfg.decay_fused
            } else if in_view(h.centre_in_odom) {
                cfg.decay_unfused
            } else {
                cfg.decay_out_of_view
            };
        }
        self.hypotheses.retain(|h| h.p >= cfg.min_p);
        self.hypotheses.sort_by(|a, b| b.p.total_cmp(&a.p));
        self.hypotheses.truncate(cfg.max_hypotheses);
    }

    /// The most probable hypothesis.
    pub fn best(&self) -> Option<&TrackedHypothesis> {
        self.hypotheses.first()
    }

    /// All stored hypotheses, most probable first.
    pub fn hypotheses(&self) -> &[TrackedHypothesis] {
        &self.hypotheses
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stable_hypothesis_outgrows_one_that_moves_with_the_robot() {
        let cfg = TemporalConfig::default();
        let mut tracker = Tracker::default();
        let door = Point2::new(0.0, 0.0);
        for step in 0..10 {
            let camera = Point2::new(0.0, -3.0 + 0.2 * step as f64);
            // A shelf's false match: it appears at a fixed range ahead of the camera,
            // so in the odometry frame it moves along with the robot.
            let shelf = Point2::new(0.8, camera.y + 2.5);
            tracker.update(&[(door, 1.0), (shelf, 1.2)], camera, |_| true, &cfg);
        }
        let best = tracker.best().unwrap();
        assert!(best.centre_in_odom.distance(door) < 1e-9, "{tracker:?}");
        assert_eq!(best.confirmations, 10);
        assert!(
            tracker
                .hypotheses()
                .iter()
                .skip(1)
                .all(|h| h.p < 0.5 * best.p)
        );
    }

    #[test]
    fn regression_a_hypothesis_out_of_view_kept_its_probability_and_took_over_later() {
        let cfg = TemporalConfig::default();
        let mut tracker = Tracker::default();
        tracker.update(
            &[(Point2::new(0.0, 0.0), 2.0)],
            Point2::new(0.0, -3.0),
            |_| true,
            &cfg,
        );
        let before = tracker.best().unwrap().p;
        // Out of view it ages; in view and not seen, faster.
        tracker.update(&[], Point2::new(0.0, -3.0), |_| false, &cfg);
        let aged = before * cfg.decay_out_of_view;
        assert_eq!(tracker.best().unwrap().p, aged);
        tracker.update(&[], Point2::new(0.0, -3.0), |_| true, &cfg);
        assert_eq!(tracker.best().unwrap().p, aged * cfg.decay_unfused);
    }
}
