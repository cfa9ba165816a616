//! The rendered scene of a scenario: materials, lights, windows and stairs, validated
//! from the scenario file and the presets under `assets/materials` and `assets/lighting`.

use crate::check;
use crate::error::InputError;
use crate::presets::{Presets, lookup};
use crate::schema::ScenarioFile;
use doorsim_msgs::Pose2;
use doorsim_render::{Fixtures, Heights, Stairs};
use doorsim_sim::{ObstacleShape, ObstacleSpec};

pub use doorsim_camera::SceneConfig;

/// Validates the `[scene]`, `[[windows]]`, `[[stairs]]` and obstacle heights of `file`
/// (from `origin`). Returns the scene and the stairs' footprints, to append to the
/// world's obstacles after the ones the file lists.
pub fn scene_from_file(
    origin: &str,
    file: &ScenarioFile,
    presets: &Presets,
) -> Result<(SceneConfig, Vec<ObstacleSpec>), InputError> {
    let heights = Heights::default();
    let mut obstacle_heights_m = Vec::with_capacity(file.obstacles.len());
    for (i, ob) in file.obstacles.iter().enumerate() {
        let h = ob.height_m.unwrap_or(f64::from(heights.obstacle_m));
        let path = format!("obstacles[{i}].height_m");
        check::number(
            origin,
            &path,
            h,
            |h| h > 0.0 && h <= 10.0,
            "lie in (0, 10] m",
        )?;
        obstacle_heights_m.push(h as f32);
    }
    let scene = &file.scene;
    let mut materials = lookup(
        origin,
        "scene.materials",
        "",
        &presets.materials,
        &scene.materials,
    )?
    .materials;
    let o = &scene.material;
    for (slot, value) in [
        (&mut materials.wall, o.wall),
        (&mut materials.frame, o.frame),
        (&mut materials.leaf, o.leaf),
        (&mut materials.handle, o.handle),
        (&mut materials.obstacle, o.obstacle),
        (&mut materials.floor, o.floor),
        (&mut materials.ceiling, o.ceiling),
        (&mut materials.stairs, o.stairs),
        (&mut materials.window, o.window),
    ] {
        if let Some(m) = value {
            *slot = m;
        }
    }
    materials
        .validate()
        .map_err(|m| InputError::field(origin, "scene.material", m))?;
    let mut lighting = lookup(
        origin,
        "scene.lighting",
        "",
        &presets.lighting,
        &scene.lighting,
    )?
    .lighting
    .clone();
    for (field, value, slot) in [
        ("scene.ambient", scene.ambient, &mut lighting.ambient),
        (
            "scene.directional",
            scene.directional,
            &mut lighting.directional,
        ),
    ] {
        if let Some(v) = value {
            check::number(
                origin,
                field,
                v,
                |v| (0.0..=100.0).contains(&v),
                "lie within 0..=100",
            )?;
            *slot = v;
        }
    }
    for (i, lamp) in scene.lights.iter().enumerate() {
        lamp.validate()
            .map_err(|m| InputError::field(origin, &format!("scene.lights[{i}]"), m))?;
        lighting.points.push(*lamp);
    }
    for (i, w) in file.windows.iter().enumerate() {
        w.validate()
            .map_err(|m| InputError::field(origin, &format!("windows[{i}]"), m))?;
        lighting.points.extend(w.point_light());
    }
    if lighting.points.len() > doorsim_render::MAX_POINT_LIGHTS {
        return Err(InputError::field(
            origin,
            "scene.lights",
            format!(
                "{} point lights (the lighting preset's, the lamps and one per window); \
                 at most {}",
                lighting.points.len(),
                doorsim_render::MAX_POINT_LIGHTS
            ),
        ));
    }
    let mut stairs = Vec::new();
    let mut footprints = Vec::new();
    for (i, s) in file.stairs.iter().enumerate() {
        let flight = Stairs {
            start: s.start,
            heading_rad: s.heading_deg.to_radians(),
            width_m: s.width_m,
            steps: s.steps,
            rise_m: s.rise_m,
            run_m: s.run_m,
        };
        if !(s.start.x.is_finite() && s.start.y.is_finite()) {
            return Err(InputError::field(
                origin,
                &format!("stairs[{i}].start"),
                "must be finite",
            ));
        }
        flight
            .validate()
            .map_err(|m| InputError::field(origin, &format!("stairs[{i}]"), m))?;
        let length = f64::from(flight.steps) * flight.run_m;
        let centre =
            flight.start + doorsim_msgs::Point2::from_angle(flight.heading_rad).scale(0.5 * length);
        footprints.push(ObstacleSpec {
            map_from_obstacle: Pose2::from_parts(centre, flight.heading_rad),
            shape: ObstacleShape::Box {
                size_m: [length, flight.width_m],
            },
        });
        stairs.push(flight);
    }
    Ok((
        SceneConfig {
            materials,
            heights,
            lighting,
            fixtures: Fixtures {
                windows: file.windows.clone(),
                stairs,
            },
            first_stairs_obstacle: file.obstacles.len(),
            obstacle_heights_m,
        },
        footprints,
    ))
}
