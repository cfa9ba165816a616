//! The `[camera]` section, validated into a [`CameraConfig`].

use crate::check;
use crate::error::InputError;
use doorsim_camera::{
    CameraConfig, Exposure, check_head_angle_deg, intrinsics_preset, noise_preset,
};

/// Validates a scenario's `[camera]` section (from file `o`).
pub fn camera_from_file(
    o: &str,
    c: &crate::schema::CameraFile,
) -> Result<CameraConfig, InputError> {
    let intrinsics =
        intrinsics_preset(&c.preset).map_err(|m| InputError::field(o, "camera.preset", m))?;
    let rate_ok = |r: f64| r > 0.0 && r <= 100.0;
    check::number(
        o,
        "camera.rate_hz",
        c.rate_hz,
        rate_ok,
        "lie in (0, 100] Hz",
    )?;
    for (path, v) in [
        ("camera.pan_deg", c.pan_deg),
        ("camera.tilt_deg", c.tilt_deg),
    ] {
        check_head_angle_deg(v).map_err(|m| InputError::field(o, path, m))?;
    }
    let noise = noise_preset(&c.noise).map_err(|m| InputError::field(o, "camera.noise", m))?;
    for (path, v) in [
        ("camera.k1", c.k1),
        ("camera.k2", c.k2),
        ("camera.focal_error", c.focal_error),
        ("camera.principal_error_px[0]", c.principal_error_px[0]),
        ("camera.principal_error_px[1]", c.principal_error_px[1]),
    ] {
        check::number(o, path, v, |_| true, "be finite")?;
    }
    if c.k1.abs() > 1.0 || c.k2.abs() > 1.0 || c.focal_error.abs() > 0.5 {
        return Err(InputError::field(
            o,
            "camera",
            "k1, k2 must lie within ±1 and focal_error within ±0.5",
        ));
    }
    let head = doorsim_render::PanTiltSpec::preset(&c.head)
        .map_err(|m| InputError::field(o, "camera.head", m))?;
    for (path, v) in [
        ("camera.waist_deg", c.waist_deg),
        ("camera.mount_error_deg[0]", c.mount_error_deg[0]),
        ("camera.mount_error_deg[1]", c.mount_error_deg[1]),
        ("camera.mount_error_deg[2]", c.mount_error_deg[2]),
    ] {
        check_head_angle_deg(v).map_err(|m| InputError::field(o, path, m))?;
    }
    for (i, v) in c.mount_error_m.iter().enumerate() {
        let path = format!("camera.mount_error_m[{i}]");
        check::number(o, &path, *v, |v| v.abs() <= 1.0, "lie within ±1 m")?;
    }
    let mut calibration = doorsim_render::Calibration::perturbed(
        intrinsics,
        c.focal_error,
        c.principal_error_px,
        doorsim_render::RadialDistortion { k1: c.k1, k2: c.k2 },
    );
    calibration.mount_error = doorsim_render::MountError {
        translation_m: c.mount_error_m,
        rotation_rad: c.mount_error_deg.map(f64::to_radians),
    };
    if let Some(b) = c.stereo_baseline_m {
        check::number(
            o,
            "camera.stereo_baseline_m",
            b,
            |b| b > 0.0 && b <= 1.0,
            "lie in (0, 1] m",
        )?;
    }
    let exposure = match c.exposure {
        crate::schema::ExposureFile::Gain(g) if Exposure::fixed(g).is_some() => Exposure::Fixed(g),
        crate::schema::ExposureFile::Gain(g) => {
            return Err(InputError::field(
                o,
                "camera.exposure",
                format!("must be a gain in (0, 100] or \"auto\", got {g}"),
            ));
        }
        crate::schema::ExposureFile::Auto => Exposure::Auto,
    };
    Ok(CameraConfig {
        head,
        waist_rad: c.waist_deg.to_radians(),
        exposure,
        calibration,
        intrinsics,
        period_s: 1.0 / c.rate_hz,
        pan_tilt_rad: [c.pan_deg.to_radians(), c.tilt_deg.to_radians()],
        noise,
        stereo_baseline_m: c.stereo_baseline_m,
        colour: c.colour,
    })
}
