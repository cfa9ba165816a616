//! Rendering checks on the CPU adapter (GL on Mesa llvmpipe where there is no GPU).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use doorsim_msgs::{DoorEntry, DoorGeometry, OpeningDirection, Point2};
use doorsim_render::{
    Backend, CameraNoise, Fixtures, Frame, Heights, INVALID_DEPTH_M, Intrinsics, Lighting,
    Materials, PointLight, Renderer, ShapeKind, Stairs, Window, build_mesh, build_moving_mesh,
    build_static_mesh, camera_from_optical,
};
use glam::{DAffine3, DVec3};
use rand::SeedableRng;

fn renderer() -> Renderer {
    Renderer::new(Backend::Auto)
        .expect("a graphics adapter (EGL + Mesa llvmpipe on CPU-only machines)")
}

fn rect(x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<Point2> {
    vec![
        Point2::new(x0, y0),
        Point2::new(x1, y0),
        Point2::new(x1, y1),
        Point2::new(x0, y1),
    ]
}

/// A camera at `position` (map, z up) looking along `yaw` with no tilt.
fn world_from_optical(position: DVec3, yaw_rad: f64) -> DAffine3 {
    DAffine3::from_translation(position)
        * DAffine3::from_rotation_z(yaw_rad)
        * camera_from_optical()
}

fn render(
    renderer: &mut Renderer,
    shapes: &[(ShapeKind, Vec<Point2>)],
    doors: &[(DoorEntry, f64)],
    pose: DAffine3,
) -> Frame {
    render_with(
        renderer,
        shapes,
        doors,
        &Fixtures::default(),
        &Lighting::default(),
        pose,
    )
}

fn render_with(
    renderer: &mut Renderer,
    shapes: &[(ShapeKind, Vec<Point2>)],
    doors: &[(DoorEntry, f64)],
    fixtures: &Fixtures,
    lighting: &Lighting,
    pose: DAffine3,
) -> Frame {
    let mesh = build_mesh(
        shapes,
        doors,
        fixtures,
        &Materials::default(),
        &Heights::default(),
    );
    renderer.set_mesh(&mesh).unwrap();
    renderer
        .render(pose, &Intrinsics::KINECT_V1, lighting, 1.0)
        .unwrap()
}

#[test]
fn a_wall_two_metres_ahead_reads_two_metres_at_the_centre() {
    let mut r = renderer();
    // Wall face at x = 2.0, camera at the origin 1.2 m up looking along +x.
    let wall = (ShapeKind::Wall, rect(2.0, 2.2, -3.0, 3.0));
    let frame = render(
        &mut r,
        &[wall],
        &[],
        world_from_optical(DVec3::new(0.0, 0.0, 1.2), 0.0),
    );
    let d = frame.depth_at(320, 240);
    assert!((d - 2.0).abs() <= 0.01, "centre depth {d} m");
    // Metric depth is along the optical axis, so it is 2 m across the whole wall.
    assert!((frame.depth_at(100, 240) - 2.0).abs() <= 0.01);
    assert!(frame.grey_at(320, 240) > 0);
}

#[test]
fn a_frame_corner_lands_where_the_pinhole_model_puts_it() {
    let mut r = renderer();
    // A jamb-like box whose near vertical edge is at (2.0, 0.3); camera 1.9 m up.
    let jamb = (ShapeKind::Frame, rect(2.0, 2.1, 0.3, 0.36));
    let pose = world_from_optical(DVec3::new(0.0, 0.0, 1.9), 0.0);
    let frame = render(&mut r, &[jamb], &[], pose);
    let k = Intrinsics::KINECT_V1;
    // The box's silhouette: on the right, its far vertical edge at (2.1, 0.3) (the side face
    // at y = 0.3 faces the camera); on top, its near top edge at x = 2.0, at the frame
    // height (door height + 5 cm head).
    let height = f64::from(Heights::default().door_m) + 0.05;
    let far = DVec3::new(2.1, 0.3, height);
    let near_top = DVec3::new(2.0, 0.3, height);
    let [u_edge, _] = k
        .project(pose.inverse().transform_point3(far).to_array())
        .unwrap();
    let [_, v_top] = k
        .project(pose.inverse().transform_point3(near_top).to_array())
        .unwrap();
    // Pixel i is drawn iff its centre (i in these coordinates) lies inside the shape.
    // The box is what lies 2.0–2.2 m away (the floor and ceiling are further).
    let on_box = |u: u32, v: u32| (1.95..2.2).contains(&frame.depth_at(u, v));
    let row = 240u32;
    for i in (u_edge.floor() as i64 - 3)..=(u_edge.ceil() as i64 + 3) {
        let covered = on_box(i as u32, row);
        let expected = (i as f64) < u_edge;
        if (i as f64 - u_edge).abs() > 0.5 {
            assert_eq!(covered, expected, "column {i}, edge at u = {u_edge:.3}");
        }
    }
    let column = (u_edge - 3.0) as u32;
    for j in (v_top.floor() as i64 - 3)..=(v_top.ceil() as i64 + 3) {
        let covered = on_box(column, j as u32);
        if (j as f64 - v_top).abs() > 0.5 {
            assert_eq!(
                covered,
                (j as f64) > v_top,
                "row {j}, top at v = {v_top:.3}"
            );
        }
    }
}

fn door() -> DoorEntry {
    DoorEntry {
        id: "d".into(),
        hinge: Point2::new(2.0, -0.45),
        lock: Point2::new(2.0, 0.45),
        direction: OpeningDirection::Left,
        geometry: DoorGeometry {
            width_inside: 0.88,
            width_outside: 0.84,
            hinge_offset: 0.01,
            depth_inside: 0.0,
            depth_outside: 0.02,
            leaf_thickness: 0.04,
            jamb_width: 0.05,
            casing_width: 0.0,
            casing_thickness: 0.0,
            frame_wall_gap: 0.0,
            handle_offset: 0.06,
            handle_height: 1.05,
        },
    }
}

#[test]
fn a_leaf_at_thirty_degrees_shows_its_edge_where_geometry_says() {
    let mut r = renderer();
    let door = door();
    let angle = 30f64.to_radians();
    // The leaf as the physics world has it: a box turned about the hinge.
    let (sin, cos) = angle.sin_cos();
    let g = &door.geometry;
    let leaf = leaf_at(&door, angle);
    let pose = world_from_optical(DVec3::new(0.0, 0.0, 1.2), 0.0);
    let frame = render(&mut r, &[(ShapeKind::Leaf, leaf)], &[], pose);
    let k = Intrinsics::KINECT_V1;
    // The free edge of the leaf on its outside face (the face towards the camera), 0.6 m up.
    let (u_leaf, v_leaf) = (g.leaf_reach(), -g.leaf_thickness);
    let corner = door.to_map(Point2::new(
        u_leaf * cos - v_leaf * sin,
        u_leaf * sin + v_leaf * cos,
    ));
    let edge = DVec3::new(corner.x, corner.y, 0.6);
    let [u, v] = k
        .project(pose.inverse().transform_point3(edge).to_array())
        .unwrap();
    let row = v.round() as u32;
    // The leaf swings towards the camera's side and away to −x in view: find where the
    // drawn run ends next to the projected edge, within a pixel.
    let drawn: Vec<bool> = (0..k.width)
        .map(|i| frame.depth_at(i, row) != INVALID_DEPTH_M)
        .collect();
    let transitions: Vec<f64> = (1..k.width as usize)
        .filter(|&i| drawn[i] != drawn[i - 1])
        .map(|i| i as f64 - 0.5)
        .collect();
    let nearest = transitions
        .iter()
        .map(|t| (t - u).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(
        nearest <= 0.5,
        "leaf edge projects to u = {u:.2}; transitions {transitions:?}"
    );
    // Its depth there matches the geometry.
    let inside = if drawn[(u - 2.0) as usize] {
        u - 2.0
    } else {
        u + 2.0
    };
    let d = frame.depth_at(inside as u32, row);
    let expected = pose.inverse().transform_point3(edge).z;
    assert!(
        (f64::from(d) - expected).abs() < 0.05,
        "depth {d} vs {expected}"
    );
}

#[test]
fn the_same_inputs_give_the_same_image() {
    let mut r = renderer();
    let shapes = vec![
        (ShapeKind::Wall, rect(2.0, 2.2, -3.0, -0.5)),
        (ShapeKind::Wall, rect(2.0, 2.2, 0.5, 3.0)),
        (ShapeKind::Obstacle, rect(1.0, 1.4, -1.0, -0.6)),
    ];
    let doors = vec![(door(), 0.5)];
    let pose = world_from_optical(DVec3::new(0.0, 0.1, 1.1), 0.1);
    let a = render(&mut r, &shapes, &doors, pose);
    let b = render(&mut r, &shapes, &doors, pose);
    assert_eq!(a, b);
    let mut other = renderer();
    let c = render(&mut other, &shapes, &doors, pose);
    let differing = a
        .grey
        .iter()
        .zip(&c.grey)
        .filter(|(x, y)| x.abs_diff(**y) > 2)
        .count();
    assert!(
        differing * 1000 < a.grey.len(),
        "{differing} grey pixels differ"
    );
}

/// The leaf outline in the map as the physics world has it: a box turned about the hinge.
fn leaf_at(door: &DoorEntry, angle_rad: f64) -> Vec<Point2> {
    let g = &door.geometry;
    let (sin, cos) = angle_rad.sin_cos();
    [
        (g.hinge_offset, 0.0),
        (g.leaf_reach(), 0.0),
        (g.leaf_reach(), -g.leaf_thickness),
        (g.hinge_offset, -g.leaf_thickness),
    ]
    .into_iter()
    .map(|(u, v)| door.to_map(Point2::new(u * cos - v * sin, u * sin + v * cos)))
    .collect()
}

#[test]
fn the_metal_handle_has_depth_when_clean_and_none_under_the_kinect_model() {
    let mut r = renderer();
    let door = door();
    let g = &door.geometry;
    // The lever on the camera's face of the closed leaf (canonical −y faces −x here),
    // 1.05 m up, 9.5 cm proud of the leaf's centre line.
    let lever = door.to_map(Point2::new(
        g.leaf_reach() - g.handle_offset - 0.06,
        -g.leaf_thickness - 0.055,
    ));
    let pose = world_from_optical(DVec3::new(lever.x - 0.7, lever.y, g.handle_height), 0.0);
    let clean = render(
        &mut r,
        &[(ShapeKind::Leaf, leaf_at(&door, 0.0))],
        &[(door.clone(), 0.0)],
        pose,
    );
    let specular: Vec<usize> = (0..clean.depth_m.len())
        .filter(|&i| clean.is_specular(i))
        .collect();
    assert!(specular.len() > 200, "{} handle pixels", specular.len());
    for &i in &specular {
        let d = clean.depth_m[i];
        // Lever 0.69–0.71 m, neck and key plate up to the leaf face at 0.755 m.
        assert!((0.68..0.76).contains(&d), "handle pixel {i} at {d} m");
    }
    let mut noisy = clean.clone();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    CameraNoise::KINECT_V1.apply(&mut noisy, &Intrinsics::KINECT_V1, &mut rng);
    assert!(
        specular
            .iter()
            .all(|&i| noisy.depth_m[i] == INVALID_DEPTH_M)
    );
    // The painted leaf around it keeps its return.
    let leaf: Vec<usize> = (0..clean.depth_m.len())
        .filter(|&i| !clean.is_specular(i) && (0.75..0.77).contains(&clean.depth_m[i]))
        .collect();
    let kept = leaf
        .iter()
        .filter(|&&i| noisy.depth_m[i] != INVALID_DEPTH_M)
        .count();
    assert!(
        leaf.len() > 10_000 && kept * 10 > leaf.len() * 9,
        "{kept} of {} leaf pixels",
        leaf.len()
    );
}

#[test]
fn a_point_light_lights_a_facing_wall_by_the_inverse_square_of_its_distance() {
    let mut r = renderer();
    let wall = (ShapeKind::Wall, rect(2.0, 2.2, -3.0, 3.0));
    let pose = world_from_optical(DVec3::new(0.0, 0.0, 1.2), 0.0);
    let mut lit_from = |x: f32| {
        let lighting = Lighting {
            ambient: 0.0,
            directional: 0.0,
            points: vec![PointLight {
                position_m: [x, 0.0, 1.2],
                intensity: 0.25,
            }],
            ..Lighting::default()
        };
        let f = render_with(
            &mut r,
            std::slice::from_ref(&wall),
            &[],
            &Fixtures::default(),
            &lighting,
            pose,
        );
        // Mean over a 5×5 patch straight behind the light: texture averages out.
        let sum: u32 = (318..323)
            .flat_map(|u| (238..243).map(move |v| (u, v)))
            .map(|(u, v)| u32::from(f.grey_at(u, v)))
            .sum();
        f64::from(sum) / 25.0
    };
    let albedo = f64::from(Materials::default().wall.albedo);
    let (at_1m, at_half_m) = (lit_from(1.0), lit_from(1.5));
    // Radiance = albedo · intensity · cos / d²; grey level 255 is radiance 1.
    for (grey, d) in [(at_1m, 1.0), (at_half_m, 0.5)] {
        let expected = 255.0 * albedo * 0.25 / (d * d);
        assert!(
            (grey - expected).abs() <= 0.06 * expected + 1.0,
            "{grey} at {d} m, expected {expected}"
        );
    }
    assert!(at_half_m > 3.5 * at_1m);
}

#[test]
fn a_window_pane_is_bright_at_the_wall_face_and_lights_the_room() {
    let mut r = renderer();
    let wall = (ShapeKind::Wall, rect(2.0, 2.2, -3.0, 3.0));
    let window = Window {
        a: Point2::new(2.0, -0.5),
        b: Point2::new(2.0, 0.5),
        sill_m: 0.9,
        head_m: 2.0,
        light: 1.0,
    };
    let pose = world_from_optical(DVec3::new(0.0, 0.0, 1.2), 0.0);
    let lighting = Lighting {
        points: window.point_light().into_iter().collect(),
        ..Lighting::default()
    };
    let fixtures = Fixtures {
        windows: vec![window],
        stairs: Vec::new(),
    };
    let lit = render_with(
        &mut r,
        std::slice::from_ref(&wall),
        &[],
        &fixtures,
        &lighting,
        pose,
    );
    let dark = render(&mut r, &[wall], &[], pose);
    assert_eq!(lit.grey_at(320, 240), 255, "the pane saturates");
    assert!((lit.depth_at(320, 240) - 1.995).abs() < 0.01);
    // Below the sill (0.6 m up, 2 m ahead: row 240 + 525·0.6/2), the window's light adds
    // to the wall's.
    let below = 240 + 158;
    assert!(
        u32::from(lit.grey_at(320, below)) > u32::from(dark.grey_at(320, below)) + 20,
        "{} vs {}",
        lit.grey_at(320, below),
        dark.grey_at(320, below)
    );
}

#[test]
fn stairs_show_a_riser_every_run_at_each_step_height() {
    let mut r = renderer();
    let fixtures = Fixtures {
        windows: Vec::new(),
        stairs: vec![Stairs {
            start: Point2::new(2.0, 0.0),
            heading_rad: 0.0,
            width_m: 1.2,
            steps: 5,
            rise_m: 0.2,
            run_m: 0.3,
        }],
    };
    // A camera looking level at height z sees the riser of step floor(z / rise): 0.3 m
    // further for every step.
    for (z, riser_x) in [(0.1, 2.0), (0.3, 2.3), (0.5, 2.6), (0.9, 3.2)] {
        let pose = world_from_optical(DVec3::new(0.0, 0.0, z), 0.0);
        let f = render_with(&mut r, &[], &[], &fixtures, &Lighting::default(), pose);
        let d = f.depth_at(320, 240);
        assert!((d - riser_x as f32).abs() < 0.01, "at {z} m up: {d} m");
    }
}

#[test]
fn back_face_culling_keeps_every_inward_face_of_a_closed_room() {
    let mut r = renderer();
    let walls = [
        rect(-3.0, 3.0, 3.0, 3.1),
        rect(-3.0, 3.0, -3.1, -3.0),
        rect(3.0, 3.1, -3.1, 3.1),
        rect(-3.1, -3.0, -3.1, 3.1),
    ]
    .map(|o| (ShapeKind::Wall, o));
    for yaw in [0.0, 1.0, 2.0, 3.0, 4.0, 5.0] {
        let pose = world_from_optical(DVec3::new(0.5, -0.3, 1.2), yaw);
        let f = render(&mut r, &walls, &[], pose);
        let holes = f.depth_m.iter().filter(|d| **d == INVALID_DEPTH_M).count();
        assert_eq!(holes, 0, "yaw {yaw}: {holes} pixels see out of the room");
    }
}

#[test]
fn a_moving_mesh_on_a_static_one_renders_as_the_whole_mesh_does() {
    let mut r = renderer();
    let door = door();
    let walls = vec![
        (ShapeKind::Wall, rect(1.95, 2.05, -3.0, -0.5)),
        (ShapeKind::Wall, rect(1.95, 2.05, 0.5, 3.0)),
        (ShapeKind::Wall, rect(4.0, 4.1, -3.0, 3.0)),
    ];
    let (materials, heights) = (Materials::default(), Heights::default());
    let pose = world_from_optical(DVec3::new(0.3, 0.2, 1.1), 0.1);
    let shoot = |r: &mut Renderer| {
        r.render(pose, &Intrinsics::KINECT_V1, &Lighting::default(), 1.0)
            .unwrap()
    };
    let fixed = build_static_mesh(&walls, &[&door], &Fixtures::default(), &materials, &heights);
    for angle in [30f64.to_radians(), 75f64.to_radians()] {
        let leaf = vec![(ShapeKind::Leaf, leaf_at(&door, angle))];
        let mut all = walls.clone();
        all.extend(leaf.clone());
        let whole = build_mesh(
            &all,
            &[(door.clone(), angle)],
            &Fixtures::default(),
            &materials,
            &heights,
        );
        r.set_mesh(&whole).unwrap();
        let expected = shoot(&mut r);
        // The static part once, the leaf and handles on top (and again at the next angle).
        if angle < 1.0 {
            r.set_mesh(&fixed).unwrap();
        }
        r.set_moving_mesh(&build_moving_mesh(
            &leaf,
            &[(door.clone(), angle)],
            &materials,
            &heights,
        ))
        .unwrap();
        let layered = shoot(&mut r);
        assert_eq!(expected, layered, "leaf at {angle} rad");
    }
}

/// Renderers made, used and dropped on threads that then exit (rayon pools of `--jobs`,
/// test threads) corrupted the heap in EGL's per-thread state at exit; all graphics calls
/// now run on the one render thread. Each thread's frames must also equal the main
/// thread's, whichever thread asked.
#[test]
fn regression_renderers_on_threads_that_exit_corrupted_the_heap() {
    let wall = (ShapeKind::Wall, rect(2.0, 2.2, -3.0, 3.0));
    let pose = world_from_optical(DVec3::new(0.0, 0.0, 1.2), 0.1);
    let expected = render(&mut renderer(), std::slice::from_ref(&wall), &[], pose);
    for _round in 0..3 {
        let frames: Vec<Frame> = (0..4)
            .map(|_| {
                let wall = wall.clone();
                std::thread::spawn(move || render(&mut renderer(), &[wall], &[], pose))
            })
            .collect::<Vec<_>>()
            .into_iter()
            .map(|t| t.join().unwrap())
            .collect();
        assert!(frames.iter().all(|f| *f == expected));
    }
}

#[test]
fn a_colour_frame_keeps_the_grey_and_depth_and_its_luma_is_the_grey() {
    let mut r = renderer();
    let mut materials = Materials::default();
    materials.wall.colour = [0.9, 0.35, 0.2]; // brick red
    let mesh = build_mesh(
        &[(ShapeKind::Wall, rect(2.0, 2.2, -3.0, 3.0))],
        &[],
        &Fixtures::default(),
        &materials,
        &Heights::default(),
    );
    r.set_mesh(&mesh).unwrap();
    let (k, light) = (Intrinsics::KINECT_V1, Lighting::default());
    let pose = world_from_optical(DVec3::new(0.0, 0.0, 1.2), 0.0);
    let plain = r.render(pose, &k, &light, 1.0).unwrap();
    let colour = r.render_colour(pose, &k, &light, 1.0).unwrap();
    assert!(plain.rgb.is_empty());
    assert_eq!(colour.rgb.len(), 3 * colour.grey.len());
    assert_eq!(
        (&plain.grey, &plain.depth_m),
        (&colour.grey, &colour.depth_m)
    );
    let i = (240 * k.width + 320) as usize;
    let [red, green, blue] = [0, 1, 2].map(|c| f32::from(colour.rgb[3 * i + c]));
    // The wall's hue: red over green over blue, in the material's proportions.
    assert!(red > green && green > blue, "{red} {green} {blue}");
    assert!((green / red - 0.35 / 0.9).abs() < 0.03, "{red} {green}");
    let luma = doorsim_render::luma([red, green, blue]);
    let grey = f32::from(colour.grey[i]);
    assert!((luma - grey).abs() <= 1.5, "luma {luma} vs grey {grey}");
    // The next plain frame has no colour left over.
    assert!(r.render(pose, &k, &light, 1.0).unwrap().rgb.is_empty());
}
