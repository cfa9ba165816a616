//! `train handle`: seed 002 §4.1's handle cascade from rendered crops and the handles'
//! saturation template, scored on held-out frames.

use super::args::TrainHandleArgs;
use super::{CliError, progress_bar, thread_pool, validate_jobs, write_json};
use doorsim_eval::handle_data::{self, TrainParams};
use doorsim_scenario::presets::Presets;
use doorsim_scenario::suite::{builtin_suites, load_inputs};
use doorsim_scenario::{InputError, Scenario};

pub(crate) fn train_handle(args: TrainHandleArgs, presets: &Presets) -> Result<(), CliError> {
    let jobs = validate_jobs(args.jobs)?;
    validate(&args)?;
    let scenario = builtin_scenario(&args.scenario, presets)?;
    let render = |count: usize, seed: u64, what: &str| {
        let bar = progress_bar(count, what);
        let frames = handle_data::render_frames(&scenario, count, seed, || bar.inc(1))
            .map_err(|e| CliError::Other(anyhow::anyhow!(e)));
        bar.finish_and_clear();
        frames
    };
    let frames = render(args.frames, args.seed, "rendering handles")?;
    let held_out = render(
        args.test_frames,
        args.seed ^ 0x005e_ed0f_4e1d,
        "rendering held-out",
    )?;
    let params = TrainParams {
        max_stages: args.stages,
        seed: args.seed,
        ..TrainParams::default()
    };
    let (models, report) = thread_pool(jobs)?
        .install(|| {
            handle_data::train_and_score(&scenario.name, &frames, &held_out, &params, |s| {
                eprintln!(
                    "stage {}: {} stumps, hit rate {:.4}, false alarms {:.4} of {} negatives ({} windows tried)",
                    s.stage, s.stumps, s.hit_rate, s.false_alarm, s.negatives, s.tried
                )
            })
        })
        .map_err(|e| CliError::Other(anyhow::anyhow!(e)))?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    }
    let cascade = &models.cascade;
    write_json(&args.out, cascade)?;
    let saturation_path = args.out.with_file_name("handle_saturation.json");
    write_json(&saturation_path, &models.saturation)?;
    let report_path = args.out.with_file_name("handle_report.json");
    write_json(&report_path, &report)?;
    let h = report.held_out;
    println!(
        "trained {} stages ({} stumps) on {} positives and {} negative images; held out: {} of {} handles found, {:.2} false detections per search region, {:.2} per whole frame, centres off by {:.1} px",
        cascade.stages.len(),
        report.stumps,
        report.positives,
        report.negative_images,
        h.found,
        h.frames,
        h.false_per_region,
        h.false_per_frame,
        h.centre_error_px
    );
    let c = report.held_out_colour;
    println!(
        "with the saturation check (intersection ≥ {:.3}): {} of {} found, {:.2} false detections per search region, {:.2} per whole frame",
        report.saturation_min_intersection,
        c.found,
        c.frames,
        c.false_per_region,
        c.false_per_frame
    );
    let k = report.keyslot_colour;
    println!(
        "keyslot on the held-out frames: {} of {} placed, along the face within {:.1} mm (median), {:.1} mm (90 %)",
        k.found,
        k.frames,
        1e3 * k.median_along_error_m,
        1e3 * k.p90_along_error_m
    );
    println!(
        "keyslot depth from the stereo pair ({} cm baseline): {} of {} matched, within {:.1} mm (median), {:.1} mm (90 %)",
        100.0 * handle_data::STEREO_BASELINE_M,
        k.stereo_found,
        k.found,
        1e3 * k.median_depth_error_m,
        1e3 * k.p90_depth_error_m
    );
    println!(
        "wrote {}, {} and {}",
        args.out.display(),
        saturation_path.display(),
        report_path.display()
    );
    Ok(())
}

fn validate(args: &TrainHandleArgs) -> Result<(), InputError> {
    for (flag, value, min, max) in [
        ("--frames", args.frames, 10, 100_000),
        ("--test-frames", args.test_frames, 1, 100_000),
        ("--stages", args.stages, 1, 40),
    ] {
        if !(min..=max).contains(&value) {
            return Err(InputError::new(
                flag,
                format!("must be {min} to {max}, got {value}"),
            ));
        }
    }
    Ok(())
}

/// The built-in scenario called `name`.
fn builtin_scenario(name: &str, presets: &Presets) -> Result<Scenario, InputError> {
    let mut known = Vec::new();
    for (suite, _) in builtin_suites() {
        for s in load_inputs(&[suite.to_owned()], presets)? {
            if s.name == name {
                return Ok(s);
            }
            known.push(s.name);
        }
    }
    known.sort();
    known.dedup();
    Err(InputError::new(
        "--scenario",
        format!(
            "no built-in scenario '{name}' (known: {})",
            known.join(", ")
        ),
    ))
}
