//! Per-section validation of a scenario file, in the order `Scenario::from_file` runs it:
//! each section's numbers, names and presets checked, errors naming the field path.

use crate::check::{count, finite_point, non_negative, positive};
use crate::error::InputError;
use crate::presets::{Presets, RobotPreset, lookup};
use crate::scenario::{DoorTemplate, MAX_TRIALS, Pipeline, SonarConfig, Task};
use crate::schema::{ObstacleKind, ScenarioFile};
use doorsim_msgs::{DoorEntry, Point2, Pose2};
use doorsim_sim::{LidarSpec, ObstacleShape, ObstacleSpec, WallSpec};

/// The header: name, trials, time step, time limit, control rate, pipelines.
pub(crate) fn header(
    o: &str,
    stem: &str,
    file: &ScenarioFile,
) -> Result<(String, Vec<Pipeline>), InputError> {
    let name = file.name.clone().unwrap_or_else(|| stem.to_string());
    if name.trim().is_empty() {
        return Err(InputError::field(o, "name", "must not be empty"));
    }
    count(file.trials, MAX_TRIALS).map_err(|m| InputError::field(o, "trials", m))?;
    positive(o, "time_limit_s", file.time_limit_s)?;
    positive(o, "dt_s", file.dt_s)?;
    if file.dt_s > 0.05 {
        return Err(InputError::field(
            o,
            "dt_s",
            format!(
                "{} s is too coarse for contact physics (at most 0.05 s)",
                file.dt_s
            ),
        ));
    }
    if file.time_limit_s / file.dt_s > 1e8 {
        return Err(InputError::field(
            o,
            "time_limit_s",
            "more than 10⁸ physics steps per trial",
        ));
    }
    positive(o, "control_rate_hz", file.control_rate_hz)?;
    if let Some(r) = file.min_success_rate.filter(|r| !(0.0..=1.0).contains(r)) {
        return Err(InputError::field(
            o,
            "min_success_rate",
            format!("must be a rate in [0, 1], got {r}"),
        ));
    }
    let pipelines = match &file.pipelines {
        None => vec![Pipeline::Oracle],
        Some(list) if list.is_empty() => {
            return Err(InputError::field(
                o,
                "pipelines",
                "must name at least one pipeline",
            ));
        }
        Some(list) => list
            .iter()
            .enumerate()
            .map(|(i, n)| {
                Pipeline::parse(n).map_err(|m| InputError::field(o, &format!("pipelines[{i}]"), m))
            })
            .collect::<Result<Vec<_>, _>>()?,
    };

    Ok((name, pipelines))
}

/// `[[rooms]]` expanded into closed walls, then `[[walls]]`.
pub(crate) fn walls(o: &str, file: &ScenarioFile) -> Result<Vec<WallSpec>, InputError> {
    let mut walls = Vec::new();
    for (i, room) in file.rooms.iter().enumerate() {
        let path = format!("rooms[{i}]");
        finite_point(o, &format!("{path}.min"), room.min)?;
        finite_point(o, &format!("{path}.max"), room.max)?;
        positive(
            o,
            &format!("{path}.wall_thickness_m"),
            room.wall_thickness_m,
        )?;
        if room.min.x >= room.max.x || room.min.y >= room.max.y {
            return Err(InputError::field(
                o,
                &path,
                "min must be below and left of max",
            ));
        }
        walls.push(WallSpec {
            points: vec![
                room.min,
                Point2::new(room.max.x, room.min.y),
                room.max,
                Point2::new(room.min.x, room.max.y),
            ],
            thickness_m: room.wall_thickness_m,
            closed: true,
        });
    }
    for (i, wall) in file.walls.iter().enumerate() {
        let path = format!("walls[{i}]");
        if wall.points.len() < 2 {
            return Err(InputError::field(
                o,
                &format!("{path}.points"),
                "a wall needs at least two points",
            ));
        }
        for (k, p) in wall.points.iter().enumerate() {
            finite_point(o, &format!("{path}.points[{k}]"), *p)?;
        }
        positive(o, &format!("{path}.thickness_m"), wall.thickness_m)?;
        walls.push(WallSpec {
            points: wall.points.clone(),
            thickness_m: wall.thickness_m,
            closed: wall.closed,
        });
    }

    Ok(walls)
}

/// `doors[i]`: preset or geometry and dynamics, hinge/lock, state and angle distributions.
pub(crate) fn door(
    o: &str,
    i: usize,
    file: &ScenarioFile,
    presets: &Presets,
) -> Result<DoorTemplate, InputError> {
    let door = &file.doors[i];
    let path = format!("doors[{i}]");
    if file.doors[..i].iter().any(|d| d.id == door.id) {
        return Err(InputError::field(
            o,
            &format!("{path}.id"),
            format!("door id '{}' is used twice", door.id),
        ));
    }
    let preset = match &door.preset {
        Some(p) => Some(lookup(
            o,
            &format!("{path}.preset"),
            "door",
            &presets.doors,
            p,
        )?),
        None => None,
    };
    let geometry = door
        .geometry
        .clone()
        .or_else(|| preset.map(|p| p.geometry.clone()))
        .ok_or_else(|| InputError::field(o, &path, "needs a preset or a geometry table"))?;
    let dynamics = door
        .dynamics
        .clone()
        .or_else(|| preset.map(|p| p.dynamics.clone()))
        .ok_or_else(|| InputError::field(o, &path, "needs a preset or a dynamics table"))?;
    finite_point(o, &format!("{path}.hinge"), door.hinge)?;
    finite_point(o, &format!("{path}.lock"), door.lock)?;
    let entry = DoorEntry {
        id: door.id.clone(),
        hinge: door.hinge,
        lock: door.lock,
        direction: door.direction,
        geometry,
    };
    if entry.width() < 0.2 {
        return Err(InputError::field(
            o,
            &format!("{path}.lock"),
            format!("hinge and lock are only {:.3} m apart", entry.width()),
        ));
    }
    entry
        .geometry
        .validate(entry.width())
        .map_err(|e| InputError::field(o, &format!("{path}.geometry"), e.to_string()))?;
    positive(
        o,
        &format!("{path}.dynamics.leaf_mass_kg"),
        dynamics.leaf_mass_kg,
    )?;
    non_negative(
        o,
        &format!("{path}.dynamics.hinge_damping_nms_per_rad"),
        dynamics.hinge_damping_nms_per_rad,
    )?;
    non_negative(
        o,
        &format!("{path}.dynamics.hinge_friction_nm"),
        dynamics.hinge_friction_nm,
    )?;
    non_negative(
        o,
        &format!("{path}.dynamics.closer_stiffness_nm_per_rad"),
        dynamics.closer_stiffness_nm_per_rad,
    )?;
    if !(dynamics.max_opening_deg > 0.0 && dynamics.max_opening_deg < 180.0) {
        return Err(InputError::field(
            o,
            &format!("{path}.dynamics.max_opening_deg"),
            format!("must be in (0, 180), got {}", dynamics.max_opening_deg),
        ));
    }
    if door.state.values().is_empty() {
        return Err(InputError::field(
            o,
            &format!("{path}.state"),
            "empty distribution: choice has no values",
        ));
    }
    if let Some(angle) = &door.angle_deg {
        let angle_path = format!("{path}.angle_deg");
        angle.validate(o, &angle_path)?;
        if angle
            .support_points()
            .iter()
            .any(|a| *a < 0.0 || *a > dynamics.max_opening_deg)
        {
            return Err(InputError::field(
                o,
                &angle_path,
                format!(
                    "angles must lie in [0, max_opening_deg = {}]",
                    dynamics.max_opening_deg
                ),
            ));
        }
    }
    Ok(DoorTemplate {
        entry,
        dynamics,
        state: door.state.clone(),
        angle_deg: door.angle_deg.clone(),
    })
}

/// `[[obstacles]]`: boxes and cylinders.
pub(crate) fn obstacles(o: &str, file: &ScenarioFile) -> Result<Vec<ObstacleSpec>, InputError> {
    let mut obstacles = Vec::new();
    for (i, ob) in file.obstacles.iter().enumerate() {
        let path = format!("obstacles[{i}]");
        finite_point(o, &format!("{path}.center"), ob.center)?;
        let shape = match ob.kind {
            ObstacleKind::Box => {
                let size = ob
                    .size_m
                    .ok_or_else(|| InputError::field(o, &path, "a box needs size_m = [x, y]"))?;
                positive(o, &format!("{path}.size_m[0]"), size[0])?;
                positive(o, &format!("{path}.size_m[1]"), size[1])?;
                ObstacleShape::Box { size_m: size }
            }
            ObstacleKind::Cylinder => {
                let r = ob
                    .radius_m
                    .ok_or_else(|| InputError::field(o, &path, "a cylinder needs radius_m"))?;
                positive(o, &format!("{path}.radius_m"), r)?;
                ObstacleShape::Cylinder { radius_m: r }
            }
        };
        if !ob.yaw_deg.is_finite() {
            return Err(InputError::field(
                o,
                &format!("{path}.yaw_deg"),
                "must be finite",
            ));
        }
        obstacles.push(ObstacleSpec {
            map_from_obstacle: Pose2::from_parts(ob.center, ob.yaw_deg.to_radians()),
            shape,
        });
    }

    Ok(obstacles)
}

/// `[sonar]`: the robot preset's sonar ring, another one, or none (`enabled = false`).
/// The arm: the robot preset's, another preset, or none (`robot.arm`).
pub(crate) fn arm(
    o: &str,
    file: &ScenarioFile,
    robot_preset: &RobotPreset,
    presets: &Presets,
) -> Result<Option<doorsim_msgs::ArmSpec>, InputError> {
    let name = file.robot.arm.as_deref().or(robot_preset.arm.as_deref());
    match name {
        None | Some("none") => Ok(None),
        Some(name) => crate::presets::lookup(o, "robot.arm", "arm", &presets.arms, name)
            .map(|a| Some(a.clone())),
    }
}

pub(crate) fn sonar(
    o: &str,
    file: &ScenarioFile,
    robot_preset: &RobotPreset,
    presets: &Presets,
) -> Result<Option<SonarConfig>, InputError> {
    let s = &file.sonar;
    if s.enabled == Some(false) {
        if s.preset.is_some() || s.noise_std_m.is_some() {
            return Err(InputError::field(
                o,
                "sonar.enabled",
                "the sonar is off: drop sonar.preset and sonar.noise_std_m, or enable it",
            ));
        }
        return Ok(None);
    }
    let Some(name) = s.preset.clone().or_else(|| robot_preset.sonar.clone()) else {
        return match (s.enabled, s.noise_std_m) {
            (None, None) => Ok(None),
            _ => Err(InputError::field(
                o,
                "sonar.preset",
                format!(
                    "robot '{}' has no sonar ring; name one (known: {})",
                    file.robot.preset,
                    crate::presets::names(&presets.sonars)
                ),
            )),
        };
    };
    let preset = lookup(o, "sonar.preset", "sonar", &presets.sonars, &name)?;
    preset
        .ring
        .check()
        .map_err(|e| InputError::field(o, "sonar.preset", e.to_string()))?;
    let mut model = preset.model.clone();
    if let Some(noise) = s.noise_std_m {
        non_negative(o, "sonar.noise_std_m", noise)?;
        model.noise_std_m = noise;
    }
    Ok(Some(SonarConfig {
        spec: preset.ring.clone(),
        model,
    }))
}

/// `[robot]` and `[lidar]`: the robot preset, start distributions and the LiDAR.
pub(crate) fn robot_and_lidar<'p>(
    o: &str,
    file: &ScenarioFile,
    presets: &'p Presets,
) -> Result<(&'p RobotPreset, LidarSpec), InputError> {
    let robot_preset = lookup(
        o,
        "robot.preset",
        "robot",
        &presets.robots,
        &file.robot.preset,
    )?;
    for (path, dist) in [
        ("robot.x_m", &file.robot.x_m),
        ("robot.y_m", &file.robot.y_m),
    ] {
        dist.validate(o, path)?;
        if let Some(m) = crate::check::coordinate_problem(dist.max_abs()) {
            return Err(InputError::field(o, path, m));
        }
    }
    file.robot.yaw_deg.validate(o, "robot.yaw_deg")?;
    let lidar_name = file
        .lidar
        .preset
        .clone()
        .unwrap_or_else(|| robot_preset.lidar.clone());
    let mut lidar = lookup(o, "lidar.preset", "lidar", &presets.lidars, &lidar_name)?
        .spec
        .clone();
    if let Some(noise) = file.lidar.noise_std_m {
        non_negative(o, "lidar.noise_std_m", noise)?;
        lidar.noise_std_m = noise;
    }
    if let Some(k) = file.lidar.average_scans {
        count(u64::from(k), 1000).map_err(|m| InputError::field(o, "lidar.average_scans", m))?;
        lidar.average_scans = k;
    }

    Ok((robot_preset, lidar))
}

/// `[localisation]` and `[odometry]` error models.
pub(crate) fn error_models(o: &str, file: &ScenarioFile) -> Result<(), InputError> {
    let loc = &file.localisation;
    loc.x_m.validate(o, "localisation.x_m")?;
    loc.y_m.validate(o, "localisation.y_m")?;
    loc.yaw_deg.validate(o, "localisation.yaw_deg")?;
    loc.door_distance_fraction
        .validate(o, "localisation.door_distance_fraction")?;
    file.odometry
        .scale_error
        .validate(o, "odometry.scale_error")?;
    non_negative(o, "odometry.noise_fraction", file.odometry.noise_fraction)?;

    Ok(())
}

/// `[task]`: the door to pass, the goal, the stuck window and stage timeouts.
pub(crate) fn task(
    o: &str,
    file: &ScenarioFile,
    doors: &[DoorTemplate],
) -> Result<Task, InputError> {
    let task = &file.task;
    let door_index = doors
        .iter()
        .position(|d| d.entry.id == task.door)
        .ok_or_else(|| {
            InputError::field(o, "task.door", format!("no door with id '{}'", task.door))
        })?;
    finite_point(o, "task.goal", task.goal)?;
    positive(o, "task.goal_radius_m", task.goal_radius_m)?;
    positive(o, "task.stuck_time_s", task.stuck_time_s)?;
    for stage in doorsim_control::StageName::ALL {
        if let Some(limit) = task.stage_timeouts_s.of(stage) {
            positive(o, &format!("task.stage_timeouts_s.{stage}"), limit)?;
        }
    }

    goal_beyond_door(o, file, &doors[door_index].entry)?;
    Ok(Task {
        door_index,
        goal: task.goal,
        goal_radius_m: task.goal_radius_m,
        allow_leaf_contact: task.allow_leaf_contact,
        stuck_time_s: task.stuck_time_s,
        stage_timeouts_s: task.stage_timeouts_s,
    })
}

/// Refuses a goal that is not beyond the door from every start the robot can draw: success
/// means passing through the door, so the goal must lie across its plane.
fn goal_beyond_door(o: &str, file: &ScenarioFile, door: &DoorEntry) -> Result<(), InputError> {
    let door_from_map = door.map_from_door().inverse();
    let side = |p: Point2| door_from_map.transform_point(p).y;
    let goal_side = side(file.task.goal);
    let starts = crate::world_checks::start_corners(file);
    for start in starts {
        if side(start) * goal_side >= 0.0 {
            let [gx, gy] = [file.task.goal.x, file.task.goal.y];
            return Err(InputError::field(
                o,
                "task.goal",
                format!(
                    "goal ({gx:.3} m, {gy:.3} m) is not beyond door '{}' from the start ({:.3} m, {:.3} m): put it across the door's plane from every start",
                    door.id, start.x, start.y
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::presets::Presets;
    use crate::scenario::Scenario;

    const BASE: &str = include_str!("../../suites/faults/faults_person_in_doorway.toml");

    fn load(extra: &str) -> Result<Scenario, crate::InputError> {
        let presets = Presets::builtin().unwrap();
        Scenario::from_text("s.toml", "s", &format!("{BASE}\n{extra}"), &presets)
    }

    #[test]
    fn the_robot_presets_ring_is_on_unless_the_scenario_turns_it_off() {
        let on = load("").unwrap();
        let ring = on.sonar.unwrap();
        assert_eq!(ring.spec, doorsim_msgs::SonarSpec::nomad200());
        assert!(load("[sonar]\nenabled = false").unwrap().sonar.is_none());
        let quiet = load("[sonar]\nnoise_std_m = 0.0").unwrap();
        assert_eq!(quiet.sonar.unwrap().model.noise_std_m, 0.0);
    }

    #[test]
    fn sonar_errors_name_their_field() {
        let place = |extra: &str| load(extra).err().map(|e| e.place);
        assert_eq!(
            place("[sonar]\npreset = \"nope\"").as_deref(),
            Some("s.toml: sonar.preset")
        );
        assert_eq!(
            place("[sonar]\nnoise_std_m = -1.0").as_deref(),
            Some("s.toml: sonar.noise_std_m")
        );
        assert_eq!(
            place("[sonar]\nenabled = false\npreset = \"nomad200\"").as_deref(),
            Some("s.toml: sonar.enabled")
        );
        let text = BASE.replace("preset = \"nomad200\"", "preset = \"tiago_base\"");
        let presets = Presets::builtin().unwrap();
        let bare = Scenario::from_text("s.toml", "s", &text, &presets).unwrap();
        assert!(bare.sonar.is_none(), "a robot without a ring has none");
        let wanted = Scenario::from_text(
            "s.toml",
            "s",
            &format!("{text}\n[sonar]\nenabled = true"),
            &presets,
        );
        assert_eq!(
            wanted.err().map(|e| e.place).as_deref(),
            Some("s.toml: sonar.preset")
        );
    }
}
