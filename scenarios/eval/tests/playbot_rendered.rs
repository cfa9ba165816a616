//! Seed 002's phase-I door search on rendered views: the bench room's door, seen from
//! 3 m before it and 0.5 m aside through the Bumblebee-like camera in §5's five views,
//! is localised to a few centimetres, the multiscale rejection thinning the hypotheses
//! out scale by scale.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use doorsim_scenario::presets::Presets;

#[test]
fn a_rendered_door_three_metres_out_is_localised_to_within_five_centimetres() {
    let presets = Presets::builtin().unwrap();
    let scenario = doorsim_eval::bench::default_scenario(&presets).unwrap();
    let setup = scenario.sample(0).unwrap();
    let sim =
        doorsim_sim::Sim::new(&setup.world, &scenario.robot, setup.start, scenario.dt_s).unwrap();
    let door = &scenario.doors[scenario.task.door_index].entry;
    let bench = doorsim_eval::playbot_bench::run(&sim, door, 1, 1).expect("a renderer");
    assert!(
        bench.error_m < 0.05,
        "{} m ({:?})",
        bench.error_m,
        bench.stats
    );
    let h = &bench.stats.hypotheses_per_scale;
    assert_eq!(h.len(), 5);
    assert!(h.windows(2).all(|w| w[1] < 2 * w[0]), "{h:?}");
    assert!(bench.stats.corners > 100, "{:?}", bench.stats);
}

/// Phases II and III (§5): three tilts at the pan of the door from 2.5 m and 2 m, searched
/// about a previous phase's door 10 cm and 5° off, find the door within the 5 cm the arm
/// needs.
#[test]
fn a_rendered_door_in_the_later_phases_views_is_localised_to_within_five_centimetres() {
    let presets = Presets::builtin().unwrap();
    let scenario = doorsim_eval::bench::default_scenario(&presets).unwrap();
    let setup = scenario.sample(0).unwrap();
    let door = &scenario.doors[scenario.task.door_index].entry;
    for phase in [2, 3] {
        let sim = doorsim_sim::Sim::new(&setup.world, &scenario.robot, setup.start, scenario.dt_s)
            .unwrap();
        let bench = doorsim_eval::playbot_bench::run(&sim, door, phase, 1).expect("a renderer");
        eprintln!(
            "phase {phase}: {} m, {:?}, {:?} s",
            bench.error_m, bench.stats, bench.search_s
        );
        assert!(
            bench.error_m < 0.05,
            "phase {phase}: {} m ({:?})",
            bench.error_m,
            bench.stats
        );
    }
}

/// Seed 002 §4.1 on rendered close views the committed cascade never saw (a seed of its
/// own): the handle is found in the region an estimate predicts, the keyslot's ray meets
/// the face within a centimetre of the keyslot along it, and the stereo pair gives its
/// depth within a centimetre; the saturation check keeps those handles.
#[test]
fn the_committed_handle_cascade_places_the_keyslot_within_a_centimetre() {
    use doorsim_eval::handle_data::{evaluate_keyslot, render_frames};
    let presets = Presets::builtin().unwrap();
    let scenario = doorsim_scenario::suite::load_inputs(&["seed002".to_owned()], &presets)
        .unwrap()
        .into_iter()
        .find(|s| s.name == "seed002_playbot")
        .unwrap();
    let frames = render_frames(&scenario, 30, 77, || {}).expect("a renderer");
    let cascade = doorsim_perception::playbot::handle_cascade().unwrap();
    let saturation = doorsim_perception::playbot::handle_saturation().unwrap();
    let eval = evaluate_keyslot(&cascade, &frames, Some(&saturation));
    assert!(eval.found >= 22, "{eval:?}");
    assert!(eval.median_along_error_m < 0.01, "{eval:?}");
    // §4.2: the keyslot's depth from the 12 cm pair.
    assert!(eval.stereo_found >= 12, "{eval:?}");
    assert!(eval.median_depth_error_m < 0.01, "{eval:?}");
}
