//! Applies one trial's [`FaultPlan`] between the simulated robot and its stack: scans lost
//! whole or in sectors, the localiser's jump, slipping wheels, a walking person. Each
//! fault that fires is logged as a [`FaultEvent`] in the trial's result, so a failure can
//! be traced to it.

use doorsim_control::DiffDriveKinematics;
use doorsim_msgs::{LaserScan, Pose2, Twist2, WheelSpeeds, normalize_angle};
use doorsim_scenario::faults::FaultPlan;
use doorsim_sim::Sim;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A fault that fired during a trial: the first time, and how often.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultEvent {
    /// `lidar_scan_lost`, `lidar_sector_lost`, `localisation_jump`, `wheel_slip` or
    /// `person_in_doorway`.
    pub kind: String,
    /// When it first fired, seconds since the trial start.
    pub first_s: f64,
    /// How many times it fired (scans lost, or physics steps slipping or in the doorway).
    pub count: u64,
}

/// The faults of one running trial.
pub(crate) struct FaultInjector {
    plan: FaultPlan,
    rng: ChaCha8Rng,
    jumped: bool,
    person: Option<usize>,
    events: Vec<FaultEvent>,
}

impl FaultInjector {
    /// Injects `plan`, drawing run-time events from `rng`; puts its person into `sim`.
    pub(crate) fn new(plan: FaultPlan, rng: ChaCha8Rng, sim: &mut Sim) -> Self {
        let person = plan
            .person
            .map(|p| sim.add_person(p.position(0.0), p.radius_m));
        Self {
            plan,
            rng,
            jumped: false,
            person,
            events: Vec::new(),
        }
    }

    /// The faults that fired, in the order they first did.
    pub(crate) fn events(&self) -> &[FaultEvent] {
        &self.events
    }

    fn fired(&mut self, kind: &str, now_s: f64) {
        match self.events.iter_mut().find(|e| e.kind == kind) {
            Some(e) => e.count += 1,
            None => self.events.push(FaultEvent {
                kind: kind.to_string(),
                first_s: now_s,
                count: 1,
            }),
        }
    }

    /// The scan the stack receives: `None` when lost whole; a lost sector's beams read
    /// "no return" (`+inf`, REP-117) and lose their labels' meaning (`Nothing`).
    pub(crate) fn scan(&mut self, now_s: f64, mut scan: LaserScan) -> Option<LaserScan> {
        let Some(d) = self.plan.lidar_dropout else {
            return Some(scan);
        };
        if self.rng.random_bool(d.scan_probability) {
            self.fired("lidar_scan_lost", now_s);
            return None;
        }
        if d.sector_width_rad > 0.0 && self.rng.random_bool(d.sector_probability) {
            let centre = self
                .rng
                .random_range(-std::f64::consts::PI..std::f64::consts::PI);
            for i in 0..scan.ranges.len() {
                if normalize_angle(scan.angle(i) - centre).abs() <= 0.5 * d.sector_width_rad {
                    scan.ranges[i] = f32::INFINITY;
                    if let Some(label) = scan.labels.get_mut(i) {
                        *label = doorsim_msgs::BeamLabel::Nothing;
                    }
                }
            }
            self.fired("lidar_sector_lost", now_s);
        }
        Some(scan)
    }

    /// The localiser's `map_from_odom` after a jump due by `now_s` (once), else unchanged.
    pub(crate) fn localisation(
        &mut self,
        now_s: f64,
        map_from_odom: Pose2,
        odom_from_base: Pose2,
    ) -> Pose2 {
        let Some(jump) = self.plan.localisation_jump else {
            return map_from_odom;
        };
        if self.jumped || now_s < jump.at_s {
            return map_from_odom;
        }
        self.jumped = true;
        self.fired("localisation_jump", now_s);
        let believed = map_from_odom * odom_from_base;
        let jumped = Pose2::new(
            believed.x + jump.shift_in_map.x,
            believed.y + jump.shift_in_map.y,
            normalize_angle(believed.theta + jump.turn_rad),
        );
        jumped * odom_from_base.inverse()
    }

    /// The fraction of each wheel's rim speed lost to slip at `now_s`, `[left, right]`.
    fn slip(&self, now_s: f64) -> Option<[f64; 2]> {
        self.plan
            .wheel_slip
            .filter(|s| (s.from_s..s.to_s).contains(&now_s))
            .map(|s| s.fraction)
    }

    /// The wheel speeds the ground sees for commanded `wheels` in a trial with wheel slip
    /// (`None` without: the commanded speeds stand): slipping wheels lose their fraction
    /// (the encoders still count the commanded rotation).
    pub(crate) fn ground_wheels(&mut self, now_s: f64, wheels: WheelSpeeds) -> Option<WheelSpeeds> {
        self.plan.wheel_slip?;
        let Some([left, right]) = self.slip(now_s) else {
            return Some(wheels);
        };
        self.fired("wheel_slip", now_s);
        Some(WheelSpeeds {
            left_mps: wheels.left_mps * (1.0 - left),
            right_mps: wheels.right_mps * (1.0 - right),
        })
    }

    /// The twist the wheel encoders report at `now_s`: the true twist, or under slip the
    /// twist of the wheels' rotation (the ground speed undone by the slip fraction).
    pub(crate) fn encoder_twist(
        &self,
        now_s: f64,
        true_twist: Twist2,
        ground_wheels: WheelSpeeds,
        kinematics: &DiffDriveKinematics,
    ) -> Twist2 {
        let Some([left, right]) = self.slip(now_s) else {
            return true_twist;
        };
        kinematics.twist_from_wheels(WheelSpeeds {
            left_mps: ground_wheels.left_mps / (1.0 - left),
            right_mps: ground_wheels.right_mps / (1.0 - right),
        })
    }

    /// Moves the person to where it is at `now_s`.
    pub(crate) fn move_person(&mut self, now_s: f64, sim: &mut Sim) {
        let (Some(index), Some(walk)) = (self.person, self.plan.person) else {
            return;
        };
        sim.move_person(index, walk.position(now_s));
        if walk.in_doorway(now_s) {
            self.fired("person_in_doorway", now_s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use doorsim_msgs::Point2;
    use doorsim_scenario::faults::{LidarDropout, LocalisationJump};
    use rand::SeedableRng;

    fn scan() -> LaserScan {
        LaserScan {
            stamp_s: 0.0,
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: std::f64::consts::PI / 180.0,
            range_min: 0.05,
            range_max: 10.0,
            ranges: vec![2.0; 181],
            labels: Vec::new(),
        }
    }

    fn injector(plan: FaultPlan) -> FaultInjector {
        FaultInjector {
            plan,
            rng: ChaCha8Rng::seed_from_u64(1),
            jumped: false,
            person: None,
            events: Vec::new(),
        }
    }

    #[test]
    fn a_lost_sector_reads_no_return_over_its_width() {
        let mut f = injector(FaultPlan {
            lidar_dropout: Some(LidarDropout {
                scan_probability: 0.0,
                sector_probability: 1.0,
                sector_width_rad: 30f64.to_radians(),
            }),
            ..FaultPlan::default()
        });
        let mut lost_sum = 0;
        for _ in 0..20 {
            let Some(s) = f.scan(0.1, scan()) else {
                panic!("no scan is lost whole at probability 0");
            };
            let lost = s.ranges.iter().filter(|r| r.is_infinite()).count();
            // 30° at 1° per beam: 30 or 31 beams, fewer where the sector leaves the field.
            assert!(lost <= 31, "{lost}");
            lost_sum += lost;
        }
        assert!(lost_sum > 0);
        assert_eq!(f.events()[0].kind, "lidar_sector_lost");
        assert_eq!(f.events()[0].count, 20);
    }

    #[test]
    fn the_localisation_jump_moves_the_believed_pose_once() {
        let mut f = injector(FaultPlan {
            localisation_jump: Some(LocalisationJump {
                at_s: 2.0,
                shift_in_map: Point2::new(0.3, -0.1),
                turn_rad: 0.1,
            }),
            ..FaultPlan::default()
        });
        let map_from_odom = Pose2::new(1.0, 2.0, 0.5);
        let odom_from_base = Pose2::new(0.5, 0.0, 0.2);
        assert_eq!(
            f.localisation(1.0, map_from_odom, odom_from_base),
            map_from_odom
        );
        let after = f.localisation(2.0, map_from_odom, odom_from_base);
        let before = map_from_odom * odom_from_base;
        let now = after * odom_from_base;
        assert!((now.x - before.x - 0.3).abs() < 1e-12);
        assert!((now.y - before.y + 0.1).abs() < 1e-12);
        assert!((now.theta - before.theta - 0.1).abs() < 1e-12);
        assert_eq!(f.localisation(3.0, after, odom_from_base), after);
        assert_eq!(f.events().len(), 1);
    }
}
