//! Seed 001's VDT on rendered frames: the estimate it drives blind on, against the truth.
//!
//! The `seed001_short_range` scenario (an 0.86 m low-contrast door, the uncalibrated
//! 6 mm camera, a pose estimate up to 15° and 25 % of the distance off) runs with the real
//! renderer; an observer compares the stack's door estimate with ground truth as the
//! blind traversal begins (one tick after the stage is entered: the near correction's
//! last looks move the estimate when vision stops taking them).

use doorsim_control::StageName;
use doorsim_msgs::{Point2, Pose2};
use doorsim_runner::{ObserverError, SceneView, TickView, TrialObserver, run_trial_observed};
use doorsim_scenario::presets::Presets;
use doorsim_scenario::{Pipeline, suite::load_inputs};
use doorsim_stack::RobotStack;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// The estimate's errors at the start of the blind traversal: the opening's centre in the
/// base frame (metres) and the door's heading (radians).
type Errors = Arc<Mutex<Option<(f64, f64)>>>;

struct AtBlindStart {
    errors: Errors,
    blind_ticks: usize,
}

impl TrialObserver for AtBlindStart {
    fn scene(&mut self, _scene: &SceneView<'_>) {}

    fn tick(&mut self, view: &TickView<'_>, stack: &dyn RobotStack) {
        if view.stage == StageName::BlindTraversal {
            self.blind_ticks += 1;
        }
        let begun = view.stage == StageName::BlindTraversal && self.blind_ticks == 2;
        let Some(estimate) = stack.status().estimate.filter(|_| begun) else {
            return;
        };
        let door = &view.observations.door;
        let truth = door.map_from_door().inverse() * view.map_from_base;
        let centre = Point2::new(0.5 * door.width(), 0.0);
        let at = |door_from_base: Pose2| door_from_base.inverse().transform_point(centre);
        let centre_error = at(estimate.door_from_base).distance(at(truth));
        let heading_error =
            doorsim_msgs::normalize_angle(estimate.door_from_base.theta - truth.theta).abs();
        if let Ok(mut slot) = self.errors.lock() {
            *slot = Some((centre_error, heading_error));
        }
    }

    fn finish(
        self: Box<Self>,
        _result: &doorsim_runner::TrialResult,
    ) -> Result<PathBuf, ObserverError> {
        Ok(PathBuf::new())
    }
}

/// Measured: 1.6, 1.4 and 1.5 cm and 0.9, 1.1 and 0.9° in trials 0–2 with the near
/// correction; 6.7, 4.2 and 6.5 cm and 6.5, 4.0 and 3.6° without it (and 81, 76 and 6 cm
/// before the band-summed upright edges).
#[test]
fn the_rendered_door_is_localised_within_a_few_centimetres_and_degrees_before_the_blind_drive() {
    let presets = Presets::builtin().unwrap();
    let scenario = load_inputs(&["seed001".to_string()], &presets)
        .unwrap()
        .into_iter()
        .find(|s| s.name == "seed001_short_range")
        .unwrap();
    let mut centres = Vec::new();
    let mut headings = Vec::new();
    for trial in 0..3 {
        let errors: Errors = Arc::default();
        let factory = |_: &doorsim_runner::Trial<'_>| {
            let observer: Box<dyn TrialObserver> = Box::new(AtBlindStart {
                errors: errors.clone(),
                blind_ticks: 0,
            });
            vec![Ok(observer)]
        };
        run_trial_observed(&scenario, Pipeline::Vdt, trial, &factory).unwrap();
        let got = *errors.lock().unwrap();
        let (centre, heading) = got.unwrap_or((f64::INFINITY, f64::INFINITY));
        centres.push(centre);
        headings.push(heading.to_degrees());
    }
    // The median trial: within 5 cm of the opening's centre and 5° of its heading.
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (c, h) = (median(&mut centres.clone()), median(&mut headings.clone()));
    assert!(
        c < 0.05 && h < 5.0,
        "centre errors {centres:?} m, heading errors {headings:?}°"
    );
}
