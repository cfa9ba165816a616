//! The approach on an ideal unicycle with a head that reaches its targets at once and a
//! search that finds the true door.

use super::*;

/// The door centre at the origin, its wall along x, the robot on −y.
const DOOR: DoorInOdom = DoorInOdom {
    centre_m: Point2::new(0.0, 0.0),
    normal_rad: std::f64::consts::FRAC_PI_2,
};

struct World {
    odom_from_base: Pose2,
    head: HeadState,
    stamp_s: f64,
    captures: Vec<[f64; 2]>,
    searches: Vec<u32>,
}

impl World {
    fn step(&mut self, b: &mut PlaybotBehaviour) {
        const DT: f64 = 0.05;
        let input = PlaybotInput {
            stamp_s: self.stamp_s,
            odom_from_base: self.odom_from_base,
            head: Some(self.head),
            new_frame: true,
            pan_axis_in_base_m: Point2::new(0.25, -0.25),
        };
        let out = b.tick(&input);
        match out.request {
            PlaybotRequest::Capture => self.captures.push([self.head.pan_rad, self.head.tilt_rad]),
            PlaybotRequest::Search { phase } => {
                self.searches.push(phase);
                b.found(Some(DOOR), self.odom_from_base, self.stamp_s);
            }
            PlaybotRequest::None => {}
        }
        if let Some(h) = out.head {
            self.head = HeadState {
                pan_rad: h.pan_rad,
                tilt_rad: h.tilt_rad,
            };
        }
        let p = self.odom_from_base;
        let theta = p.theta + out.twist.omega_radps * DT;
        self.odom_from_base = Pose2::new(
            p.x + out.twist.v_mps * DT * p.theta.cos(),
            p.y + out.twist.v_mps * DT * p.theta.sin(),
            theta,
        );
        self.stamp_s += DT;
    }
}

fn world(start: Pose2) -> World {
    World {
        odom_from_base: start,
        head: HeadState {
            pan_rad: 0.0,
            tilt_rad: 0.0,
        },
        stamp_s: 0.0,
        captures: Vec::new(),
        searches: Vec::new(),
    }
}

#[test]
fn three_phases_end_on_the_door_normal_at_the_horizon_facing_the_door() {
    let mut b = PlaybotBehaviour::new(PlaybotGains::default(), StageTimeouts::default());
    // 3 m before the wall, 1.5 m to the right, turned 20° away from the door.
    let mut w = world(Pose2::new(1.5, -3.0, 70f64.to_radians()));
    while b.status() == StageStatus::Running && w.stamp_s < 120.0 {
        w.step(&mut b);
    }
    assert_eq!(b.status(), StageStatus::Done, "{:?}", b.stage);
    assert_eq!(w.searches, vec![1, 2, 3]);
    // Phase I's five views at 20° up, then three tilts per later phase.
    assert_eq!(w.captures.len(), 11);
    for (view, [pan, up]) in w
        .captures
        .iter()
        .zip(PlaybotGains::default().first_views_deg)
    {
        assert!(
            (view[0] - pan.to_radians()).abs() < 1e-9 && (view[1] + up.to_radians()).abs() < 1e-9
        );
    }
    let p = w.odom_from_base;
    assert!((p.x).abs() < 0.05 && (p.y + 2.0).abs() < 0.05, "{p:?}");
    assert!(
        (p.theta - DOOR.normal_rad).abs() < 1f64.to_radians(),
        "{p:?}"
    );
}

#[test]
fn a_later_phase_points_the_head_at_the_door() {
    let mut b = PlaybotBehaviour::new(PlaybotGains::default(), StageTimeouts::default());
    let mut w = world(Pose2::new(1.5, -3.0, 70f64.to_radians()));
    while w.searches.len() < 2 && w.stamp_s < 120.0 {
        w.step(&mut b);
    }
    // Phase II's views were taken from the horizon, panned onto the door centre.
    let [pan, _] = w.captures[5];
    let axis = w.odom_from_base.transform_point(Point2::new(0.25, -0.25));
    let bearing = (DOOR.centre_m - axis).angle() - w.odom_from_base.theta;
    assert!(
        (normalize_angle(pan - bearing)).abs() < 0.02,
        "{pan} vs {bearing}"
    );
    assert!((w.odom_from_base.translation().norm() - 2.0).abs() < 0.05);
}

#[test]
fn a_door_not_found_twice_fails_the_look() {
    let mut b = PlaybotBehaviour::new(PlaybotGains::default(), StageTimeouts::default());
    let mut w = world(Pose2::new(0.0, -3.0, std::f64::consts::FRAC_PI_2));
    let mut searches = 0;
    while b.status() == StageStatus::Running && w.stamp_s < 60.0 {
        let input = PlaybotInput {
            stamp_s: w.stamp_s,
            odom_from_base: w.odom_from_base,
            head: Some(w.head),
            new_frame: true,
            pan_axis_in_base_m: Point2::new(0.0, 0.0),
        };
        let out = b.tick(&input);
        if let PlaybotRequest::Search { .. } = out.request {
            searches += 1;
            b.found(None, w.odom_from_base, w.stamp_s);
        }
        if let Some(h) = out.head {
            w.head = HeadState {
                pan_rad: h.pan_rad,
                tilt_rad: h.tilt_rad,
            };
        }
        w.stamp_s += 0.05;
    }
    assert_eq!(searches, 2);
    assert_eq!(
        b.status(),
        StageStatus::Failed(StageFailure::RetriesExhausted(StageName::Look))
    );
    assert_eq!(b.stage(), StageName::Look);
}

#[test]
fn a_head_that_never_settles_times_the_look_out() {
    let mut b = PlaybotBehaviour::new(PlaybotGains::default(), StageTimeouts::default());
    let mut t = 0.0;
    while b.status() == StageStatus::Running && t < 60.0 {
        b.tick(&PlaybotInput {
            stamp_s: t,
            odom_from_base: Pose2::default(),
            head: None,
            new_frame: true,
            pan_axis_in_base_m: Point2::new(0.0, 0.0),
        });
        t += 0.05;
    }
    assert_eq!(
        b.status(),
        StageStatus::Failed(StageFailure::Timeout(StageName::Look))
    );
}
