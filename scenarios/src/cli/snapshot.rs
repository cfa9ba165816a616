//! `snapshot`: one labelled scan, the ground truth and, when asked, a camera frame.

use super::args::SnapshotArgs;
use super::{CliError, parse_pipeline, write_json};
use doorsim_scenario::presets::Presets;
use doorsim_scenario::suite::load_inputs;
use doorsim_scenario::{InputError, Pipeline};
use std::path::PathBuf;

/// `doorsim snapshot`, validated.
struct SnapshotConfig {
    scenario: doorsim_scenario::Scenario,
    pipeline: Pipeline,
    trial: u64,
    time_s: f64,
    camera: Option<doorsim_camera::CameraRequest>,
    out: PathBuf,
}

/// `--exposure GAIN|auto`.
fn parse_exposure(text: &str) -> Result<doorsim_camera::Exposure, InputError> {
    match text {
        "auto" => Ok(doorsim_camera::Exposure::Auto),
        gain => gain
            .parse::<f32>()
            .ok()
            .and_then(doorsim_camera::Exposure::fixed)
            .ok_or_else(|| {
                InputError::new(
                    "--exposure",
                    format!("must be a gain in (0, 100] or 'auto', got '{gain}'"),
                )
            }),
    }
}

/// The one scenario of `input` (or the one named `name` in it).
fn choose_scenario(
    input: &str,
    name: Option<&str>,
    presets: &Presets,
) -> Result<doorsim_scenario::Scenario, InputError> {
    let mut scenarios = load_inputs(&[input.to_string()], presets)?;
    match name {
        Some(n) => {
            let i = scenarios.iter().position(|s| s.name == n).ok_or_else(|| {
                InputError::new("--scenario", format!("no scenario named '{n}' in {input}"))
            })?;
            Ok(scenarios.swap_remove(i))
        }
        None if scenarios.len() == 1 => Ok(scenarios.swap_remove(0)),
        None => Err(InputError::new(
            input,
            format!(
                "holds {} scenarios; pick one with --scenario NAME",
                scenarios.len()
            ),
        )),
    }
}

/// The camera flags of `doorsim snapshot`, validated before any scenario is read.
struct CameraFlags {
    /// `--camera`: `None` for none, `Some(None)` for the scenario's, else a preset.
    camera: Option<Option<doorsim_render::Intrinsics>>,
    backend: doorsim_render::Backend,
    pan_tilt_rad: [Option<f64>; 2],
    noise: Option<doorsim_render::CameraNoise>,
    exposure: Option<doorsim_camera::Exposure>,
}

impl CameraFlags {
    fn parse(args: &SnapshotArgs) -> Result<Self, InputError> {
        let noise = args
            .camera_noise
            .as_deref()
            .map(|n| {
                doorsim_camera::noise_preset(n).map_err(|m| InputError::new("--camera-noise", m))
            })
            .transpose()?;
        let backend = doorsim_render::Backend::parse(&args.backend)
            .map_err(|m| InputError::new("--backend", m))?;
        let mut pan_tilt_rad = [None; 2];
        for (i, flag, v) in [
            (0, "--pan-deg", args.pan_deg),
            (1, "--tilt-deg", args.tilt_deg),
        ] {
            if let Some(v) = v {
                doorsim_camera::check_head_angle_deg(v).map_err(|m| InputError::new(flag, m))?;
                pan_tilt_rad[i] = Some(v.to_radians());
            }
        }
        let exposure = args.exposure.as_deref().map(parse_exposure).transpose()?;
        let camera = args
            .camera
            .as_deref()
            .map(|c| match c {
                "scenario" => Ok(None),
                name => doorsim_camera::intrinsics_preset(name)
                    .map(Some)
                    .map_err(|m| InputError::new("--camera", m)),
            })
            .transpose()?;
        Ok(Self {
            camera,
            backend,
            pan_tilt_rad,
            noise,
            exposure,
        })
    }

    /// The camera to render for `scenario`: a preset on a level Playbot head, or the
    /// scenario's own, with the head, noise and exposure flags applied.
    fn request(
        &self,
        scenario: &doorsim_scenario::Scenario,
    ) -> Result<Option<doorsim_camera::CameraRequest>, InputError> {
        let mut request = match self.camera {
            None => return Ok(None),
            Some(None) => {
                let config = scenario.camera.as_ref().ok_or_else(|| {
                    InputError::new(
                        "--camera",
                        format!(
                            "'scenario' needs a [camera] section, and {} has none",
                            scenario.origin
                        ),
                    )
                })?;
                doorsim_camera::CameraRequest::from_config(config, self.backend)
            }
            Some(Some(intrinsics)) => doorsim_camera::CameraRequest {
                calibration: doorsim_render::Calibration::perturbed(
                    intrinsics,
                    0.0,
                    [0.0, 0.0],
                    doorsim_render::RadialDistortion::default(),
                ),
                exposure: doorsim_camera::Exposure::Fixed(1.0),
                head: doorsim_render::PanTiltSpec::playbot_like(),
                waist_rad: 0.0,
                pan_tilt_rad: [0.0, 0.0],
                backend: self.backend,
                noise: doorsim_render::CameraNoise::NONE,
            },
        };
        for (i, angle) in self.pan_tilt_rad.iter().enumerate() {
            if let Some(a) = angle {
                request.pan_tilt_rad[i] = *a;
            }
        }
        if let Some(n) = self.noise {
            request.noise = n;
        }
        if let Some(e) = self.exposure {
            request.exposure = e;
        }
        Ok(Some(request))
    }
}

fn snapshot_config(args: SnapshotArgs, presets: &Presets) -> Result<SnapshotConfig, InputError> {
    let pipeline = parse_pipeline("--pipeline", &args.pipeline)?;
    let camera = CameraFlags::parse(&args)?;
    if !(args.time.is_finite() && args.time >= 0.0) {
        return Err(InputError::new(
            "--time",
            format!("must be a finite time ≥ 0 s, got {}", args.time),
        ));
    }
    let scenario = choose_scenario(&args.scenario, args.name.as_deref(), presets)?;
    scenario
        .check_sensors(pipeline)
        .map_err(|m| InputError::new("--pipeline", m))?;
    if args.trial >= scenario.trials {
        return Err(InputError::new(
            "--trial",
            format!("scenario has trials 0..{}", scenario.trials),
        ));
    }
    Ok(SnapshotConfig {
        camera: camera.request(&scenario)?,
        scenario,
        pipeline,
        trial: args.trial,
        time_s: args.time,
        out: args.out,
    })
}

pub(crate) fn snapshot(args: SnapshotArgs, presets: &Presets) -> Result<(), CliError> {
    let c = snapshot_config(args, presets)?;
    let (scan, mut truth, frame) = doorsim_runner::snapshot::take(
        &c.scenario,
        c.pipeline,
        c.trial,
        c.time_s,
        c.camera.as_ref(),
    )
    .map_err(|e| anyhow::anyhow!(e))?;
    let out = &c.out;
    std::fs::create_dir_all(out).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    write_json(&out.join("scan.json"), &scan)?;
    if let Some((frame, camera_truth)) = frame {
        doorsim_camera::write_images(out, &frame).map_err(|e| anyhow::anyhow!(e))?;
        println!(
            "camera {}×{} on {}: gray.png, depth_mm.png, depth_m.npy",
            frame.width, frame.height, camera_truth.adapter
        );
        truth.camera = Some(camera_truth);
    }
    write_json(&out.join("truth.json"), &truth)?;
    println!(
        "snapshot of {} trial {} at t = {:.2} s: {} beams → {}/scan.json, {}/truth.json",
        c.scenario.name,
        c.trial,
        truth.time_s,
        scan.ranges.len(),
        out.display(),
        out.display()
    );
    Ok(())
}
