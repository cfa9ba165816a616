use super::*;

/// An 0.86 m door at x ∈ [0, 0.86] of the door frame, goal 1.6 m beyond.
fn view(door_from_base: Pose2) -> DoorView {
    DoorView {
        door_from_base,
        passage_x_m: [0.03, 0.83],
        goal_in_door: Point2::new(0.43, 1.6),
        approach_distance_m: 0.0,
        opening_angle_rad: std::f64::consts::FRAC_PI_2,
        leaf: crate::LeafInBase {
            handle_m: [0.0; 3],
            toward_hinge: Point2::new(0.0, -1.0),
            handle_radius_m: 0.8,
        },
    }
}

fn input(stamp_s: f64, at: Pose2, pan_rad: f64, new_frame: bool) -> VdtInput {
    VdtInput {
        stamp_s,
        view: view(at),
        head: Some(HeadState {
            pan_rad,
            tilt_rad: 0.0,
        }),
        new_frame,
        converged: true,
        camera_in_base: Point2::new(0.15, 0.0),
        // On the floor, the floor-view tilt is level: the tests of the pan see it so.
        camera_height_m: 0.0,
        hypothesis_in_base: None,
    }
}

const FACING: f64 = std::f64::consts::FRAC_PI_2;

/// Ticks with the head always on its last target, one frame per tick: the stage, pan
/// and vision use after each.
fn run_search(b: &mut VdtBehaviour, at: Pose2) -> Vec<(StageName, f64, VisionUse)> {
    let mut pan = 0.0;
    let mut seen = Vec::new();
    for i in 0..20 {
        let out = b.tick(&input(0.1 * i as f64, at, pan, true));
        pan = out.head.map_or(pan, |h| h.pan_rad);
        seen.push((b.stage(), pan, out.vision));
    }
    seen
}

#[test]
fn the_initial_search_looks_straight_then_clockwise_then_counter_clockwise_then_servos() {
    let mut b = VdtBehaviour::new(VdtGains::default(), StageTimeouts::default());
    assert_eq!(b.stage(), StageName::Initialize);
    // 3 m before the door, facing it, on its centre line: the door is straight ahead.
    let at = Pose2::new(0.43, -3.0, FACING);
    let seen = run_search(&mut b, at);
    let pans: Vec<f64> = seen
        .iter()
        .filter(|(s, _, _)| *s == StageName::InitialSearch)
        .map(|(_, p, _)| *p)
        .collect();
    // Vision fuses the looks and commits only when the search ends (§3.1 state 2).
    let uses: Vec<(StageName, VisionUse)> = seen.iter().map(|(s, _, v)| (*s, *v)).collect();
    assert!(
        uses.iter()
            .all(|(s, v)| (*s == StageName::InitialSearch) == (*v == VisionUse::Search)),
        "{uses:?}"
    );
    // Straight (0), then cw (negative), then ccw (positive); offset 15° + 0.3 / 2.85 rad.
    let offset = 15f64.to_radians() + 0.3 / (3.0 - 0.15f64);
    assert!(pans.iter().any(|p| p.abs() < 1e-3));
    assert!(pans.iter().any(|p| (p + offset).abs() < 0.01), "{pans:?}");
    assert!(pans.iter().any(|p| (p - offset).abs() < 0.01), "{pans:?}");
    assert_eq!(b.stage(), StageName::Servo);
    assert_eq!(b.status(), StageStatus::Running);
}

#[test]
fn a_look_whose_frames_gave_a_hypothesis_then_focuses_its_centre() {
    let mut b = VdtBehaviour::new(VdtGains::default(), StageTimeouts::default());
    // 1.4 m before the door, facing it; every frame finds an opening ahead on the right.
    let at = Pose2::new(0.43, -1.4, FACING);
    let found = Point2::new(1.3, -0.5);
    let mut pan = 0.0;
    let mut pans: Vec<f64> = Vec::new();
    for i in 0..40 {
        let mut tick = input(0.1 * i as f64, at, pan, true);
        tick.hypothesis_in_base = Some((found, 1.0));
        pan = b.tick(&tick).head.map_or(pan, |h| h.pan_rad);
        if b.stage() == StageName::InitialSearch && pans.last() != Some(&pan) {
            pans.push(pan);
        }
    }
    let focus = (found - Point2::new(0.15, 0.0)).angle();
    let offset = 15f64.to_radians() + 0.3 / 1.4;
    let expected = [0.0, focus, -offset, focus, offset, focus];
    assert_eq!(pans.len(), expected.len(), "{pans:?}");
    for (p, e) in pans.iter().zip(expected) {
        assert!((p - e).abs() < 0.01, "{pans:?} against {expected:?}");
    }
    // The search has ended (here, already at the traverse point, past the servo).
    assert_ne!(b.stage(), StageName::InitialSearch);
}

#[test]
fn a_look_focuses_its_most_probable_hypothesis_and_ends_after_the_focused_frames() {
    let [a, b, c] = [
        (Point2::new(1.0, 0.2), 0.5),
        (Point2::new(1.2, -0.4), 0.9),
        (Point2::new(0.8, 0.6), 0.1),
    ];
    let look = LookProgress::start(Look::Clockwise);
    let look = look
        .after(1, Some(a), false)
        .and_then(|l| l.after(2, Some(b), false));
    let focused = look.and_then(|l| l.after(3, Some(c), true));
    assert_eq!(focused.and_then(|l| l.focus_in_base()), Some(b.0));
    assert_eq!(focused.map(|l| l.frames), Some(0));
    // A stronger hypothesis in the focused frames does not move the focus.
    let still = focused.and_then(|l| l.after(1, Some((a.0, 5.0)), false));
    assert_eq!(still.and_then(|l| l.focus_in_base()), Some(b.0));
    assert_eq!(still.and_then(|l| l.after(3, None, true)), None);
    // A look whose frames gave nothing ends with them.
    assert_eq!(
        LookProgress::start(Look::Straight).after(3, None, true),
        None
    );
}

#[test]
fn the_search_offset_grows_as_the_door_gets_closer() {
    let b = VdtBehaviour::new(VdtGains::default(), StageTimeouts::default());
    let far = Geometry::new(&view(Pose2::new(0.43, -4.5, FACING)), -1.0, &b.gains);
    let near = Geometry::new(&view(Pose2::new(0.43, -1.3, FACING)), -1.0, &b.gains);
    assert!(b.search_offset_rad(&near) > b.search_offset_rad(&far));
}

#[test]
fn a_frame_taken_while_the_head_still_turns_does_not_count() {
    let mut b = VdtBehaviour::new(VdtGains::default(), StageTimeouts::default());
    let at = Pose2::new(0.43, -3.0, FACING);
    for i in 0..10 {
        // The head is stuck 10° off the straight look.
        b.tick(&input(0.1 * i as f64, at, 0.17, true));
    }
    assert_eq!(b.stage(), StageName::InitialSearch);
}

#[test]
fn the_search_tilts_the_head_to_show_the_floor_under_a_far_door_and_waits_for_the_tilt() {
    let gains = VdtGains::default();
    let below = gains.floor_below_axis_rad.unwrap();
    let mut b = VdtBehaviour::new(gains, StageTimeouts::default());
    // 4 m before the door centre, the camera 1.2 m up and 0.15 m ahead of the base.
    let at = Pose2::new(0.43, -4.0, FACING);
    let tilted = |stamp_s: f64, tilt_rad: f64| VdtInput {
        camera_height_m: 1.2,
        head: Some(HeadState {
            pan_rad: 0.0,
            tilt_rad,
        }),
        ..input(stamp_s, at, 0.0, true)
    };
    let out = b.tick(&tilted(0.0, 0.0));
    let distance = 4.0 - 0.15;
    let expected = 1.2f64.atan2(distance) - below;
    let tilt = out.head.map(|h| h.tilt_rad).unwrap();
    assert!((tilt - expected).abs() < 0.01, "{tilt} vs {expected}");
    // A head still tilting has not settled: its frames do not count.
    for i in 1..5 {
        b.tick(&tilted(0.1 * i as f64, 0.01 * i as f64));
    }
    let frames = |b: &VdtBehaviour| match b.stage {
        Stage::InitialSearch(progress) => Some(progress.frames),
        _ => None,
    };
    assert_eq!(frames(&b), Some(0));
    // Once on the tilt they count …
    b.tick(&tilted(0.5, tilt));
    assert_eq!(frames(&b), Some(1));
    // … and so they do where the tilt stopped short of it (a joint limit).
    b.tick(&tilted(0.6, 0.05));
    assert_eq!(frames(&b), Some(1));
    b.tick(&tilted(0.7, 0.05));
    assert_eq!(frames(&b), Some(2));
    // Close by, the floor would need more than the limit: the head stays level.
    let near = VdtInput {
        view: view(Pose2::new(0.43, -1.0, FACING)),
        ..tilted(0.8, tilt)
    };
    assert!(1.2f64.atan2(0.85) - below > b.gains.max_tilt_rad);
    assert_eq!(b.tick(&near).head.map(|h| h.tilt_rad), Some(0.0));
}

/// The paper's behaviour: blind from the traverse point, no near correction.
fn seed_001_gains() -> VdtGains {
    VdtGains {
        near_distance_m: None,
        ..VdtGains::default()
    }
}

#[test]
fn servo_reaches_the_traverse_point_then_corrects_then_drives_blind_to_the_goal() {
    let mut b = VdtBehaviour::new(seed_001_gains(), StageTimeouts::default());
    run_search(&mut b, Pose2::new(0.43, -3.0, FACING));
    assert_eq!(b.stage(), StageName::Servo);
    // At the traverse point, 1.4 m before the plane, facing the door.
    let at_point = Pose2::new(0.43, -1.4, FACING);
    let out = b.tick(&input(3.0, at_point, 0.0, false));
    assert_eq!(b.stage(), StageName::FinalCorrection);
    assert_eq!(out.vision, VisionUse::Track);
    for i in 0..4 {
        b.tick(&input(3.1 + 0.1 * i as f64, at_point, 0.0, true));
    }
    assert_eq!(b.stage(), StageName::BlindTraversal);
    let out = b.tick(&input(4.0, Pose2::new(0.43, -0.5, FACING), 0.0, false));
    assert!(
        out.vision == VisionUse::Frozen && out.twist.v_mps > 0.0,
        "{out:?}"
    );
    assert_eq!(out.head.map(|h| h.pan_rad), Some(0.0));
    b.tick(&input(8.0, Pose2::new(0.43, 0.9, FACING), 0.0, false));
    b.tick(&input(9.0, Pose2::new(0.43, 1.6, FACING), 0.0, false));
    assert_eq!(b.status(), StageStatus::Done);
}

/// Ticks at `at` with the head on its last target, one frame per tick, until the stage
/// changes or vision freezes (a drive begins); returns the pans asked for and the vision
/// uses, tick by tick.
fn look_until_next_stage(b: &mut VdtBehaviour, at: Pose2, t0: f64) -> Vec<(f64, VisionUse)> {
    let stage = b.stage();
    let mut pan = 0.0;
    let mut seen = Vec::new();
    for i in 0..40 {
        let out = b.tick(&input(t0 + 0.1 * i as f64, at, pan, true));
        pan = out.head.map_or(pan, |h| h.pan_rad);
        seen.push((pan, out.vision));
        if b.stage() != stage || out.vision == VisionUse::Frozen {
            break;
        }
    }
    seen
}

#[test]
fn the_near_correction_looks_at_each_jamb_from_the_traverse_point_and_from_close_by() {
    let mut b = VdtBehaviour::new(VdtGains::default(), StageTimeouts::default());
    run_search(&mut b, Pose2::new(0.43, -3.0, FACING));
    let at_point = Pose2::new(0.43, -1.4, FACING);
    b.tick(&input(3.0, at_point, 0.0, false));
    look_until_next_stage(&mut b, at_point, 3.1);
    assert_eq!(b.stage(), StageName::NearCorrection);
    // From the traverse point: the hinge jamb (low x: left, positive pan), then the lock
    // jamb; frames are matched only with the head on a jamb.
    let far = look_until_next_stage(&mut b, at_point, 4.0);
    let hinge = (0.4f64).atan2(1.4 - 0.15);
    let looked = |seen: &[(f64, VisionUse)], pan: f64| {
        seen.iter()
            .any(|(p, v)| (p - pan).abs() < 1e-6 && *v == VisionUse::NearLook)
    };
    assert!(looked(&far, hinge) && looked(&far, -hinge), "{far:?}");
    assert_eq!(far.last().map(|s| s.1), Some(VisionUse::Frozen), "{far:?}");
    // Driving to the near stop: vision frozen (which applies the looks), head ahead.
    let out = b.tick(&input(6.0, Pose2::new(0.43, -1.2, FACING), 0.0, false));
    assert!(
        out.twist.v_mps > 0.0 && out.vision == VisionUse::Frozen,
        "{out:?}"
    );
    let at_stop = Pose2::new(0.43, -0.75, FACING);
    b.tick(&input(8.0, at_stop, 0.0, false));
    let near = look_until_next_stage(&mut b, at_stop, 8.1);
    let hinge = (0.4f64).atan2(0.75 - 0.15);
    assert!(looked(&near, hinge) && looked(&near, -hinge), "{near:?}");
    assert_eq!(b.stage(), StageName::BlindTraversal);
}

/// Runs the behaviour to the drive to the near stop (the traverse point's looks done).
fn drive_to_near_stop(b: &mut VdtBehaviour) -> f64 {
    run_search(b, Pose2::new(0.43, -3.0, FACING));
    let at_point = Pose2::new(0.43, -1.4, FACING);
    b.tick(&input(3.0, at_point, 0.0, false));
    look_until_next_stage(b, at_point, 3.1);
    look_until_next_stage(b, at_point, 4.0);
    6.0
}

#[test]
fn regression_a_near_drive_the_sonar_holds_up_takes_its_looks_where_it_stands() {
    // Long range 26 of seed001: 16° off, the frame in the sonar's corridor stopped the
    // base 0.32 m short of the near stop, and the stage timed out standing there.
    let mut b = VdtBehaviour::new(VdtGains::default(), StageTimeouts::default());
    let t0 = drive_to_near_stop(&mut b);
    let held = Pose2::new(0.43, -1.07, FACING);
    let stall = b.gains.near_stall_s;
    let mut t = t0;
    while t < t0 + stall - 0.2 {
        b.tick(&input(t, held, 0.0, false));
        t += 0.1;
    }
    assert!(
        b.tick(&input(t, held, 0.0, false)).twist.v_mps > 0.0,
        "still driving before the stall time"
    );
    let out = b.tick(&input(t0 + stall + 0.1, held, 0.0, false));
    assert_eq!(b.stage(), StageName::NearCorrection);
    assert_eq!(
        out.twist,
        Twist2::default(),
        "looking, not driving: {out:?}"
    );
    assert_eq!(out.vision, VisionUse::NearSettling, "{out:?}");
}

#[test]
fn a_near_drive_that_creeps_on_is_not_a_stall() {
    let mut b = VdtBehaviour::new(VdtGains::default(), StageTimeouts::default());
    let t0 = drive_to_near_stop(&mut b);
    // 2 cm a second: slow, but closing in, for twice the stall time.
    for i in 0..(20.0 * b.gains.near_stall_s) as usize {
        let y = -1.2 + 0.002 * i as f64;
        let out = b.tick(&input(
            t0 + 0.1 * i as f64,
            Pose2::new(0.43, y, FACING),
            0.0,
            false,
        ));
        assert!(out.twist.v_mps > 0.0, "tick {i}: {out:?}");
    }
}

#[test]
fn the_final_correction_turns_to_face_the_passage_before_driving_blind() {
    let mut b = VdtBehaviour::new(VdtGains::default(), StageTimeouts::default());
    run_search(&mut b, Pose2::new(0.43, -3.0, FACING));
    let skewed = Pose2::new(0.43, -1.4, FACING + 0.2);
    b.tick(&input(3.0, skewed, 0.0, false));
    let mut out = b.tick(&input(3.1, skewed, 0.0, false));
    for i in 0..5 {
        out = b.tick(&input(
            3.2 + 0.1 * i as f64,
            skewed,
            out.head.map_or(0.0, |h| h.pan_rad),
            true,
        ));
    }
    assert_eq!(b.stage(), StageName::FinalCorrection);
    assert!(
        out.twist.omega_radps < 0.0 && out.twist.v_mps == 0.0,
        "{out:?}"
    );
}

#[test]
fn a_stage_past_its_timeout_fails_naming_itself() {
    let timeouts = StageTimeouts {
        initial_search: Some(1.0),
        ..StageTimeouts::default()
    };
    let mut b = VdtBehaviour::new(VdtGains::default(), timeouts);
    let at = Pose2::new(0.43, -3.0, FACING);
    for i in 0..30 {
        // No frames arrive: the search cannot finish.
        b.tick(&input(0.1 * i as f64, at, 0.0, false));
    }
    assert_eq!(
        b.status(),
        StageStatus::Failed(StageFailure::Timeout(StageName::InitialSearch))
    );
    let out = b.tick(&input(3.1, at, 0.0, false));
    assert_eq!(out.twist, Twist2::default());
}

#[test]
fn the_pan_servo_keeps_to_the_joint_and_rate_limits() {
    let gains = VdtGains {
        pan_limits_rad: [-1.0, 1.0],
        head_rate_radps: 0.7,
        ..VdtGains::default()
    };
    let mut b = VdtBehaviour::new(gains, StageTimeouts::default());
    // The door is behind the robot: the pan saturates at the limit.
    let at = Pose2::new(0.43, -3.0, -FACING);
    for i in 0..40 {
        let out = b.tick(&input(0.1 * i as f64, at, 1.0, true));
        let head = out.head.unwrap();
        assert!(head.pan_rad.abs() <= 1.0 + 1e-12, "{head:?}");
        assert!(head.max_rate_radps.unwrap() <= 0.7);
    }
}
