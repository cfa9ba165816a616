//! Files and tables of `doorsim eval laser`: report.json, report.md, samples.csv, the
//! histograms of Figs. 5 and 6 as CSV and PNG, Table 5 across methods, and the learned
//! detectors' training curves.

use super::evaluate::{
    GroupStats, HISTOGRAM_MAX_CM, LaserEvalReport, LaserMethod, SampleResult, histogram,
    misses_by_state,
};
use doorsim_msgs::{DoorState, ViewSide};
use std::fmt::Write as _;
use std::path::Path;

/// Font for plot labels (DejaVu Sans Mono, see assets/fonts/DejaVu-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSansMono.ttf");

fn cm(value: Option<f64>) -> String {
    value.map_or("–".into(), |v| format!("{:.2}", v * 100.0))
}

fn stats_cells(s: &GroupStats) -> String {
    format!(
        "{} | {} | {} | {} | {}/{} | {}",
        cm(s.mean_m),
        cm(s.median_m),
        cm(s.mean_misses_as_20cm_m),
        s.over_20cm
            .map_or("–".into(), |v| format!("{:.1} %", v * 100.0)),
        s.samples - s.found,
        s.samples,
        s.found
    )
}

fn side_name(side: ViewSide) -> &'static str {
    match side {
        ViewSide::Inside => "inside",
        ViewSide::Outside => "outside",
    }
}

/// A Markdown table of group statistics under `title`, the rows keyed by `keys`.
fn group_table<'a>(
    out: &mut String,
    title: &str,
    keys: &[&str],
    rows: impl Iterator<Item = (Vec<String>, &'a GroupStats)>,
) {
    let columns = [
        "mean",
        "median",
        "mean, misses as 20 cm",
        "> 20 cm",
        "not found",
        "found",
    ];
    let _ = writeln!(out, "{title}");
    let _ = writeln!(out, "| {} | {} |", keys.join(" | "), columns.join(" | "));
    let _ = writeln!(out, "|{}", "---|".repeat(keys.len() + columns.len()));
    for (values, stats) in rows {
        let _ = writeln!(out, "| {} | {} |", values.join(" | "), stats_cells(stats));
    }
}

/// The report as Markdown tables, the paper's numbers beside ours.
pub fn markdown(report: &LaserEvalReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "LaserDoors-like evaluation: {} samples, seed {} (errors: mean distance of hinge, lock and corner, cm)\n",
        report.samples, report.seed
    );
    let _ = writeln!(
        out,
        "Table 1 (seed 000 §5.1.3; the paper's figures are the heuristic method's), {}",
        report.method.title()
    );
    let _ = writeln!(
        out,
        "| side | states | paper | ours mean | ours median | ours, misses as 20 cm | > 20 cm | not found | found |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
    for row in &report.table1 {
        let _ = writeln!(
            out,
            "| {} | {} | {:.2} | {} |",
            row.side,
            row.states,
            row.paper_m * 100.0,
            stats_cells(&row.ours)
        );
    }
    let (paper, found, all) = report.table5;
    let _ = writeln!(
        out,
        "\nTable 5, {} row: paper {:.1} cm, ours {} cm over detections, {} cm with each miss as 20 cm\n",
        report.method.title(),
        paper * 100.0,
        cm(found),
        cm(all)
    );
    group_table(
        &mut out,
        "By side and true state",
        &["side", "state"],
        report
            .by_side_state
            .iter()
            .map(|(side, state, s)| (vec![side_name(*side).into(), state.name().into()], s)),
    );
    group_table(
        &mut out,
        "\nBy door class, side and true state",
        &["class", "side", "state"],
        report
            .by_class_side_state
            .iter()
            .map(|(class, side, state, s)| {
                let keys = vec![
                    class.name().into(),
                    side_name(*side).into(),
                    state.name().into(),
                ];
                (keys, s)
            }),
    );
    group_table(
        &mut out,
        "\nBy angular resolution, side and true state",
        &["resolution", "side", "state"],
        report
            .by_resolution_side_state
            .iter()
            .map(|(resolution, side, state, s)| {
                let keys = vec![
                    format!("{resolution:.2}°"),
                    side_name(*side).into(),
                    state.name().into(),
                ];
                (keys, s)
            }),
    );
    let _ = writeln!(out, "\nState confusion (rows: true, columns: detected)");
    let _ = writeln!(
        out,
        "| true \\ detected | closed | unlatched | partly_open | fully_open | not found |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for (state, row) in DoorState::ALL.iter().zip(report.confusion.iter()) {
        let cells: Vec<String> = row.iter().map(usize::to_string).collect();
        let _ = writeln!(out, "| {} | {} |", state.name(), cells.join(" | "));
    }
    let _ = writeln!(
        out,
        "\nState accuracy {:.1} % of samples (not found counts as wrong), {:.1} % of detections",
        report.state_accuracy * 100.0,
        report.state_accuracy_found * 100.0
    );
    let reasons: Vec<String> = report
        .not_found
        .iter()
        .map(|(reason, n)| format!("{n} × {reason}"))
        .collect();
    let _ = writeln!(
        out,
        "Not found: {}",
        if reasons.is_empty() {
            "none".to_string()
        } else {
            reasons.join(", ")
        }
    );
    let _ = writeln!(
        out,
        "Detector time per scan: mean {:.1} µs, p99 {:.1} µs",
        report.detect_us.0, report.detect_us.1
    );
    out
}

/// Per-sample CSV.
pub fn samples_csv(results: &[SampleResult]) -> String {
    let mut out = String::from(
        "index,door_type,class,side,position,state,angle_deg,resolution_deg,effective_noise_m,detected_state,detected_angle_deg,error_m,not_found\n",
    );
    for r in results {
        let _ = writeln!(
            out,
            "{},{},{},{},{:?},{},{:.3},{:.4},{:.5},{},{},{},{}",
            r.index,
            r.door_type,
            r.class.name(),
            side_name(r.side),
            r.position,
            r.state.name(),
            r.angle_deg,
            r.resolution_deg,
            r.effective_noise_m,
            r.detected_state.map_or("", DoorState::name),
            r.detected_angle_deg
                .map_or(String::new(), |a| format!("{a:.3}")),
            r.error_m.map_or(String::new(), |e| format!("{e:.5}")),
            r.not_found.map_or(String::new(), |e| format!("{e:?}")),
        );
    }
    out
}

/// Histogram CSV: one row per 1 cm bin, counts and percentages per detected state.
pub fn histogram_csv(counts: &[[usize; HISTOGRAM_MAX_CM + 1]; 4]) -> String {
    let mut out = String::from("bin_cm");
    for state in DoorState::ALL {
        let _ = write!(out, ",{0}_count,{0}_percent", state.name());
    }
    out.push('\n');
    let totals: Vec<usize> = counts.iter().map(|row| row.iter().sum()).collect();
    for bin in 0..=HISTOGRAM_MAX_CM {
        let label = if bin == HISTOGRAM_MAX_CM {
            format!(">{HISTOGRAM_MAX_CM}")
        } else {
            format!("{bin}-{}", bin + 1)
        };
        out.push_str(&label);
        for (row, total) in counts.iter().zip(&totals) {
            let pct = 100.0 * row[bin] as f64 / (*total).max(1) as f64;
            let _ = write!(out, ",{},{pct:.2}", row[bin]);
        }
        out.push('\n');
    }
    out
}

/// Floor of the log-scale plots, percent: a zero share is drawn here.
const LOG_FLOOR_PERCENT: f64 = 0.01;

/// Draws the histogram as percentage curves per detected state, like Figs. 5 and 6, each
/// state with its own colour and marker so overlapping curves stay visible, and beside it
/// a bar per true state for the samples the detector missed (which have no detected state
/// and no error). `log` draws the percentages on a log scale.
pub fn histogram_png(
    path: &Path,
    title: &str,
    counts: &[[usize; HISTOGRAM_MAX_CM + 1]; 4],
    misses: &[(usize, usize); 4],
    log: bool,
) -> Result<(), String> {
    use plotters::prelude::*;
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "the embedded plot font is not a valid TrueType font".to_string())?;
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (1000, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let percent: Vec<Vec<f64>> = counts
        .iter()
        .map(|row| {
            let total = row.iter().sum::<usize>().max(1) as f64;
            row.iter().map(|c| 100.0 * *c as f64 / total).collect()
        })
        .collect();
    let missed: Vec<f64> = misses
        .iter()
        .map(|(m, n)| 100.0 * *m as f64 / (*n).max(1) as f64)
        .collect();
    let top = percent
        .iter()
        .flatten()
        .chain(&missed)
        .fold(0.0_f64, |a, b| a.max(*b))
        .max(1.0)
        * 1.2;
    let x_end = HISTOGRAM_MAX_CM as f64 + 4.0;
    let floor = |p: f64| if log { p.max(LOG_FLOOR_PERCENT) } else { p };
    let y_desc = "share of detections in state [%]; misses: share of samples in true state";
    let x_desc = "mean keypoint error [cm] (bin 20: > 20 cm; right: not found)";
    let colours = [BLUE, GREEN, MAGENTA, RED];
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .x_labels(12)
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(err)?;
            for (k, ((state, row), colour)) in
                DoorState::ALL.iter().zip(&percent).zip(colours).enumerate()
            {
                let total: usize = counts[k].iter().sum();
                let points: Vec<(f64, f64)> = row
                    .iter()
                    .enumerate()
                    .map(|(bin, p)| (bin as f64 + 0.5, floor(*p)))
                    .collect();
                let width = 4 - k as u32; // wider lines under narrower ones
                chart
                    .draw_series(LineSeries::new(points.clone(), colour.stroke_width(width)))
                    .map_err(err)?
                    .label(format!(
                        "{} (n = {total}; missed {} of {})",
                        state.name(),
                        misses[k].0,
                        misses[k].1
                    ))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width))
                    });
                chart
                    .draw_series(points.iter().map(|&(x, y)| match k {
                        0 => Circle::new((x, y), 4, colour.filled()).into_dyn(),
                        1 => TriangleMarker::new((x, y), 5, colour.filled()).into_dyn(),
                        2 => Cross::new((x, y), 4, colour.stroke_width(2)).into_dyn(),
                        _ => Circle::new((x, y), 5, colour.stroke_width(2)).into_dyn(),
                    }))
                    .map_err(err)?;
                // The misses of this true state as a bar right of the error axis.
                let x0 = HISTOGRAM_MAX_CM as f64 + 1.5 + 0.6 * k as f64;
                chart
                    .draw_series([Rectangle::new(
                        [(x0, floor(0.0)), (x0 + 0.5, floor(missed[k]))],
                        colour.mix(0.6).filled(),
                    )])
                    .map_err(err)?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperMiddle)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(err)?;
        }};
    }
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64);
    if log {
        draw!(
            builder
                .build_cartesian_2d(0.0..x_end, (LOG_FLOOR_PERCENT..top).log_scale())
                .map_err(err)?
        );
    } else {
        draw!(
            builder
                .build_cartesian_2d(0.0..x_end, 0.0..top)
                .map_err(err)?
        );
    }
    root.present().map_err(err)?;
    Ok(())
}

/// A short summary for stdout: Table 1, the state accuracy and where the full report is.
pub fn summary_text(report: &LaserEvalReport) -> String {
    let full = markdown(report);
    // Table 1 and the Table 5 line are the report's head, up to the first group table.
    let head = full.split("By side and true state").next().unwrap_or(&full);
    let mut out = head.trim_end().to_string();
    out.push('\n');
    for line in full.lines().filter(|l| {
        l.starts_with("State accuracy")
            || l.starts_with("Not found:")
            || l.starts_with("Detector time")
    }) {
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// Writes every output file of an evaluation into `dir`.
pub fn write_all(
    dir: &Path,
    report: &LaserEvalReport,
    results: &[SampleResult],
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
    };
    let json = serde_json::to_string_pretty(report).map_err(|e| e.to_string())?;
    write("report.json", &json)?;
    write("report.md", &markdown(report))?;
    write("samples.csv", &samples_csv(results))?;
    for (name, side, title) in [
        (
            "histogram_both",
            None,
            "Fig. 5: errors by detected state, both sides",
        ),
        (
            "histogram_inside",
            Some(ViewSide::Inside),
            "Fig. 6: errors by detected state, inside views",
        ),
    ] {
        let counts = histogram(results, side);
        let misses = misses_by_state(results, side);
        write(&format!("{name}.csv"), &histogram_csv(&counts))?;
        histogram_png(
            &dir.join(format!("{name}.png")),
            title,
            &counts,
            &misses,
            false,
        )?;
        let log_title = format!("{title} (log scale)");
        histogram_png(
            &dir.join(format!("{name}_log.png")),
            &log_title,
            &counts,
            &misses,
            true,
        )?;
    }
    Ok(())
}

/// Seed 000's Table 5 with every evaluated method beside the paper; methods not
/// evaluated are listed as such.
///
/// The unsupervised row, when `unsupervised` is given, is §5.3.5's measure instead: the
/// mean spread of its two keypoints in door coordinates over the views of each door
/// (Table 4's overall figure), on the same samples.
pub fn table5_markdown(
    reports: &[LaserEvalReport],
    unsupervised: Option<&super::learned::Table4>,
) -> String {
    let mut out = String::new();
    let samples = reports.first().map_or(0, |r| r.samples);
    let _ = writeln!(
        out,
        "Table 5 (seed 000 §6): mean distance of hinge, lock and corner, cm, on the same {samples} samples"
    );
    let _ = writeln!(
        out,
        "| method | paper | ours, all samples (a miss as 20 cm) | ours, over detections | not found | closed + unlatched | inside views |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    for method in LaserMethod::ALL {
        if let (LaserMethod::Unsupervised, Some(t4)) = (method, unsupervised) {
            let _ = writeln!(
                out,
                "| {} | {:.1} | {} (keypoint spread per door, Table 4's measure: it has no labels) | | | | {} |",
                method.title(),
                method.paper_m() * 100.0,
                cm(Some(t4.overall_m)),
                cm(Some(t4.rows[1].2.mean_abs_m())),
            );
            continue;
        }
        let Some(r) = reports.iter().find(|r| r.method == method) else {
            let _ = writeln!(
                out,
                "| {} | {:.1} | not evaluated | | | | |",
                method.title(),
                method.paper_m() * 100.0
            );
            continue;
        };
        let all = &r.table1[0].ours;
        let _ = writeln!(
            out,
            "| {} | {:.1} | {} | {} | {} / {} | {} | {} |",
            method.title(),
            method.paper_m() * 100.0,
            cm(all.mean_misses_as_20cm_m),
            cm(all.mean_m),
            all.samples - all.found,
            all.samples,
            cm(r.table1[3].ours.mean_misses_as_20cm_m),
            cm(r.table1[1].ours.mean_misses_as_20cm_m),
        );
    }
    out
}

/// The training curves as CSV: epoch, training and validation MSE (m²), validation mean
/// keypoint distance (m), seconds.
pub fn training_csv(records: &[doorsim_learned::EpochRecord]) -> String {
    let mut out =
        String::from("epoch,train_loss_m2,validation_loss_m2,validation_error_m,seconds\n");
    for r in records {
        let _ = writeln!(
            out,
            "{},{:.6e},{:.6e},{:.5},{:.2}",
            r.epoch, r.train_loss, r.validation_loss, r.validation_error_m, r.seconds
        );
    }
    out
}

/// The unsupervised training's epochs as CSV.
pub fn pair_training_csv(records: &[doorsim_learned::PairEpochRecord]) -> String {
    let mut out = String::from("epoch,train_loss,validation_spread_m,seconds\n");
    for r in records {
        let _ = writeln!(
            out,
            "{},{:.6e},{:.5},{:.2}",
            r.epoch, r.train_loss, r.validation_spread_m, r.seconds
        );
    }
    out
}

/// The training and validation loss per epoch on a log scale, as a PNG.
pub fn training_png(
    path: &Path,
    title: &str,
    records: &[doorsim_learned::EpochRecord],
) -> Result<(), String> {
    use plotters::prelude::*;
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "the embedded plot font is not a valid TrueType font".to_string())?;
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let losses = records
        .iter()
        .flat_map(|r| [r.train_loss, r.validation_loss]);
    let (lo, hi) = losses.fold((f64::INFINITY, 0.0_f64), |(a, b), v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo.is_finite() && lo > 0.0 {
        (lo * 0.8, hi * 1.25)
    } else {
        (1e-6, 1.0)
    };
    let last = records.len().max(2) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(80)
        .build_cartesian_2d(1.0..last, (lo..hi).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("epoch")
        .y_desc("MSE [m²]")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    for (name, colour, pick) in [("training", BLUE, 0usize), ("validation", RED, 1usize)] {
        let points: Vec<(f64, f64)> = records
            .iter()
            .map(|r| {
                let v = if pick == 0 {
                    r.train_loss
                } else {
                    r.validation_loss
                };
                (r.epoch as f64, v.max(lo))
            })
            .collect();
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}
