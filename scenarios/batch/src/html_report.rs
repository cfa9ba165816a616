//! `doorsim report RUN_DIR`: a self-contained HTML page of a run with PNG plots — the
//! success table with Wilson intervals, failures by reason and by stage, the success rate
//! against each sampled parameter (binned, with intervals), the clearance and deviation
//! distributions over trials that passed the door, and links to the run's recordings.

use crate::batch::BatchError;
use crate::report::{RunSummary, wilson_ci95};
use doorsim_runner::{Outcome, TrialResult};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The embedded plot font.
const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSansMono.ttf");
/// Bins of a parameter on the success-rate plots (equal counts of trials).
const BINS: usize = 5;
/// Bins of the clearance and deviation histograms.
const HIST_BINS: usize = 20;

/// A sampled parameter of a trial that success may depend on.
struct Parameter {
    /// File-name key.
    key: &'static str,
    /// Axis label, with its unit.
    label: &'static str,
    value: fn(&TrialResult) -> Option<f64>,
}

fn localisation_error_m(r: &TrialResult) -> Option<f64> {
    Some(
        r.believed_start
            .translation()
            .distance(r.start.translation()),
    )
}

fn yaw_error_deg(r: &TrialResult) -> Option<f64> {
    Some(
        doorsim_msgs::normalize_angle(r.believed_start.theta - r.start.theta)
            .to_degrees()
            .abs(),
    )
}

const PARAMETERS: &[Parameter] = &[
    Parameter {
        key: "door_angle",
        label: "door opening angle [deg]",
        value: |r| Some(r.door_angle_deg),
    },
    Parameter {
        key: "door_width",
        label: "door width [m]",
        value: |r| r.door_width_m,
    },
    Parameter {
        key: "start_distance",
        label: "start distance to the door centre [m]",
        value: |r| r.start_distance_m,
    },
    Parameter {
        key: "position_error",
        label: "start position error (believed - true) [m]",
        value: localisation_error_m,
    },
    Parameter {
        key: "yaw_error",
        label: "start yaw error |believed - true| [deg]",
        value: yaw_error_deg,
    },
];

/// The trials of one (scenario, pipeline) row.
struct Row<'a> {
    name: &'a str,
    pipeline: &'a str,
    trials: Vec<&'a TrialResult>,
}

/// One bin of a parameter: its middle, successes and trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bin {
    /// Mean of the parameter over the bin's trials.
    pub centre: f64,
    /// Successes in the bin.
    pub successes: u64,
    /// Trials in the bin.
    pub trials: u64,
}

/// The success rate of `trials` against `value`, in up to `bins` bins of equal counts
/// (sorted by the value); trials without the value are left out.
pub fn success_by(
    trials: &[&TrialResult],
    value: fn(&TrialResult) -> Option<f64>,
    bins: usize,
) -> Vec<Bin> {
    let mut pairs: Vec<(f64, bool)> = trials
        .iter()
        .filter_map(|r| {
            value(r)
                .filter(|v| v.is_finite())
                .map(|v| (v, r.outcome == Outcome::Success))
        })
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let n = pairs.len();
    if n == 0 {
        return Vec::new();
    }
    let bins = bins.clamp(1, n);
    (0..bins)
        .map(|b| {
            let part = &pairs[b * n / bins..(b + 1) * n / bins];
            Bin {
                centre: part.iter().map(|p| p.0).sum::<f64>() / part.len().max(1) as f64,
                successes: part.iter().filter(|p| p.1).count() as u64,
                trials: part.len() as u64,
            }
        })
        .filter(|b| b.trials > 0)
        .collect()
}

/// Writes `report.html` and its plots (`report/*.png`) for the run in `dir`, whose
/// `summary.json` is `summary`; returns the page's path.
pub fn write_report(dir: &Path, summary: &RunSummary) -> Result<PathBuf, BatchError> {
    let results = crate::batch::read_results(&dir.join("results.jsonl"))?;
    let plots = dir.join("report");
    std::fs::create_dir_all(&plots).map_err(|source| BatchError::Io {
        path: plots.clone(),
        source,
    })?;
    let rows: Vec<Row<'_>> = summary
        .scenarios
        .iter()
        .map(|s| Row {
            name: &s.name,
            pipeline: s.pipeline.name(),
            trials: results
                .iter()
                .filter(|r| r.scenario == s.name && r.pipeline == s.pipeline)
                .collect(),
        })
        .collect();
    let recordings = recordings_by_trial(dir);
    let mut html = head(summary);
    html.push_str(&success_table(summary));
    html.push_str(&failure_tables(summary));
    let scenarios: Vec<&str> = dedup(rows.iter().map(|r| r.name));
    for scenario in scenarios {
        let of: Vec<&Row<'_>> = rows.iter().filter(|r| r.name == scenario).collect();
        html.push_str(&scenario_section(scenario, &of, &plots)?);
    }
    html.push_str(&failed_trials(&rows, &recordings, dir));
    html.push_str("</body>\n</html>\n");
    let page = dir.join("report.html");
    std::fs::write(&page, html).map_err(|source| BatchError::Io {
        path: page.clone(),
        source,
    })?;
    Ok(page)
}

fn dedup<'a>(names: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for n in names {
        if !out.contains(&n) {
            out.push(n);
        }
    }
    out
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn head(summary: &RunSummary) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>doorsim run report</title>\n<style>\nbody {{ font-family: sans-serif; margin: 2em; color: #222; }}\ntable {{ border-collapse: collapse; margin: 1em 0; }}\nth, td {{ border: 1px solid #bbb; padding: 0.3em 0.6em; text-align: right; }}\nth {{ background: #eee; }} td.l, th.l {{ text-align: left; }}\n.bad {{ color: #b00; font-weight: bold; }}\nimg {{ max-width: 48%; margin: 0.3em; border: 1px solid #ddd; }}\n</style>\n</head>\n<body>\n<h1>doorsim run report</h1>\n<p>doorsim {}; {} of {} planned trials{}.</p>\n",
        escape(&summary.doorsim_version),
        summary.total_trials,
        summary.planned_trials,
        if summary.complete {
            ""
        } else {
            " (the run was interrupted)"
        }
    )
}

fn cm(v: Option<f64>) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{:.1}", 100.0 * v))
}

fn success_table(summary: &RunSummary) -> String {
    let mut out = String::from(
        "<h2>Success</h2>\n<table>\n<tr><th class=\"l\">scenario</th><th class=\"l\">pipeline</th><th>trials</th><th>success</th><th>Wilson 95 %</th><th>passed the door</th><th>mean deviation [cm]</th><th>min clearance [cm]</th></tr>\n",
    );
    for s in &summary.scenarios {
        let _ = writeln!(
            out,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{:.1} %</td><td>{:.1}–{:.1} %</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&s.name),
            s.pipeline.name(),
            s.trials,
            100.0 * s.success_rate,
            100.0 * s.ci95[0],
            100.0 * s.ci95[1],
            s.passed_door,
            cm(s.lateral_deviation_m.mean),
            cm(s.min_clearance_m.min)
        );
    }
    out.push_str("</table>\n");
    out
}

fn failure_tables(summary: &RunSummary) -> String {
    let mut out = String::from(
        "<h2>Failures</h2>\n<table>\n<tr><th class=\"l\">scenario</th><th class=\"l\">pipeline</th><th class=\"l\">by reason</th><th class=\"l\">by stage</th></tr>\n",
    );
    let cell = |m: &BTreeMap<String, u64>| {
        if m.is_empty() {
            "–".to_string()
        } else {
            m.iter()
                .map(|(k, v)| format!("{} × {v}", escape(k)))
                .collect::<Vec<_>>()
                .join("<br>")
        }
    };
    for s in &summary.scenarios {
        let _ = writeln!(
            out,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
            escape(&s.name),
            s.pipeline.name(),
            cell(&s.failures),
            cell(&s.failures_by_stage)
        );
    }
    out.push_str("</table>\n");
    out
}

fn scenario_section(scenario: &str, rows: &[&Row<'_>], plots: &Path) -> Result<String, BatchError> {
    let mut out = format!("<h2>{}</h2>\n<p>", escape(scenario));
    for p in PARAMETERS {
        let series: Vec<(&str, Vec<Bin>)> = rows
            .iter()
            .map(|r| (r.pipeline, success_by(&r.trials, p.value, BINS)))
            .collect();
        // A parameter that does not vary in this scenario says nothing about success.
        let varies = series.iter().any(|(_, bins)| {
            bins.first()
                .zip(bins.last())
                .is_some_and(|(a, b)| (b.centre - a.centre).abs() > 1e-9)
        });
        if !varies {
            continue;
        }
        let file = format!("{scenario}__success_by_{}.png", p.key);
        success_plot(
            &plots.join(&file),
            &format!("{scenario}: success by {}", p.label),
            p.label,
            &series,
        )
        .map_err(|message| BatchError::Input {
            place: plots.join(&file).display().to_string(),
            message,
        })?;
        let _ = write!(
            out,
            "<img src=\"report/{}\" alt=\"success by {}\">",
            escape(&file),
            p.key
        );
    }
    for (key, label, value) in [
        (
            "clearance",
            "minimum clearance to the frame [cm]",
            (|r: &TrialResult| r.min_clearance_m) as fn(&TrialResult) -> Option<f64>,
        ),
        (
            "deviation",
            "lateral deviation at the door plane [cm]",
            |r: &TrialResult| r.lateral_deviation_m,
        ),
    ] {
        let series: Vec<(&str, Vec<f64>)> = rows
            .iter()
            .map(|r| {
                let values = r
                    .trials
                    .iter()
                    .filter(|t| t.passed_door)
                    .filter_map(|t| value(t))
                    .map(|v| 100.0 * v)
                    .collect();
                (r.pipeline, values)
            })
            .collect();
        if series.iter().all(|(_, v)| v.is_empty()) {
            continue;
        }
        let file = format!("{scenario}__{key}.png");
        histogram_plot(
            &plots.join(&file),
            &format!("{scenario}: {label}, trials that passed the door"),
            label,
            &series,
        )
        .map_err(|message| BatchError::Input {
            place: plots.join(&file).display().to_string(),
            message,
        })?;
        let _ = write!(out, "<img src=\"report/{}\" alt=\"{key}\">", escape(&file));
    }
    out.push_str("</p>\n");
    Ok(out)
}

/// `.rrd` files in the run folder's `recordings/`, by (scenario, pipeline, trial).
fn recordings_by_trial(dir: &Path) -> BTreeMap<(String, String, u64), String> {
    let mut out = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(dir.join("recordings")) else {
        return out;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".rrd") else {
            continue;
        };
        let parts: Vec<&str> = stem.split("__").collect();
        if let [scenario, pipeline, trial, ..] = parts.as_slice()
            && let Some(Ok(k)) = trial.strip_prefix("trial").map(str::parse::<u64>)
        {
            out.insert((scenario.to_string(), pipeline.to_string(), k), name);
        }
    }
    out
}

fn failed_trials(
    rows: &[Row<'_>],
    recordings: &BTreeMap<(String, String, u64), String>,
    dir: &Path,
) -> String {
    let mut out = String::from(
        "<h2>Failed trials</h2>\n<table>\n<tr><th class=\"l\">scenario</th><th class=\"l\">pipeline</th><th>trial</th><th class=\"l\">reason</th><th class=\"l\">stage</th><th>t [s]</th><th class=\"l\">recording</th></tr>\n",
    );
    let mut any = false;
    for row in rows {
        for r in row.trials.iter().filter(|r| r.outcome == Outcome::Failure) {
            any = true;
            let key = (row.name.to_string(), row.pipeline.to_string(), r.trial);
            let link = recordings.get(&key).map_or_else(
                || {
                    format!(
                        "<code>doorsim run ... --scenario {} --pipeline {} --trial {} --record-trials {}</code>",
                        escape(row.name),
                        row.pipeline,
                        r.trial,
                        r.trial
                    )
                },
                |file| format!("<a href=\"recordings/{0}\">{0}</a>", escape(file)),
            );
            let _ = writeln!(
                out,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td class=\"l bad\">{}</td><td class=\"l\">{}</td><td>{:.2}</td><td class=\"l\">{link}</td></tr>",
                escape(row.name),
                row.pipeline,
                r.trial,
                escape(&r.reason.map_or_else(|| "failure".into(), |x| x.to_string())),
                escape(&r.stage),
                r.time_s
            );
        }
    }
    if !any {
        out.push_str("<tr><td class=\"l\" colspan=\"7\">none</td></tr>\n");
    }
    out.push_str("</table>\n");
    let _ = writeln!(
        out,
        "<p>Data: <a href=\"results.jsonl\">results.jsonl</a>, <a href=\"summary.json\">summary.json</a> in {}.</p>",
        escape(&dir.display().to_string())
    );
    out
}

type PlotResult = Result<(), String>;

const COLOURS: [plotters::style::RGBColor; 6] = [
    plotters::style::RGBColor(40, 90, 200),
    plotters::style::RGBColor(220, 60, 40),
    plotters::style::RGBColor(40, 160, 70),
    plotters::style::RGBColor(160, 60, 180),
    plotters::style::RGBColor(230, 140, 20),
    plotters::style::RGBColor(90, 90, 90),
];

/// The smallest and largest of `values` (infinite bounds when there are none).
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    })
}

fn register_font() -> PlotResult {
    plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
        .map_err(|_| "the embedded plot font is not a valid TrueType font".to_string())
}

/// Success rate against a parameter: a line per pipeline, Wilson 95 % bars per bin.
fn success_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    series: &[(&str, Vec<Bin>)],
) -> PlotResult {
    use plotters::prelude::*;
    register_font()?;
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (720, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (lo, hi) = range(series.iter().flat_map(|(_, b)| b.iter().map(|b| b.centre)));
    let pad = ((hi - lo) * 0.08).max(1e-3);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d((lo - pad)..(hi + pad), 0.0..105.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("success [%] (Wilson 95 %)")
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    for (k, (pipeline, bins)) in series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let points: Vec<(f64, f64)> = bins
            .iter()
            .map(|b| (b.centre, 100.0 * b.successes as f64 / b.trials as f64))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
            .map_err(err)?
            .label(pipeline.to_string())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(bins.iter().map(|b| {
                let [l, h] = wilson_ci95(b.successes, b.trials);
                ErrorBar::new_vertical(
                    b.centre,
                    100.0 * l,
                    100.0 * b.successes as f64 / b.trials as f64,
                    100.0 * h,
                    colour.filled(),
                    6,
                )
            }))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Distributions of `values` (centimetres) as step histograms, a line per pipeline.
fn histogram_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    series: &[(&str, Vec<f64>)],
) -> PlotResult {
    use plotters::prelude::*;
    register_font()?;
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (720, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (lo, hi) = range(series.iter().flat_map(|(_, v)| v.iter().copied()));
    let (lo, hi) = (lo.min(0.0), hi.max(lo + 1.0));
    let width = (hi - lo) / HIST_BINS as f64;
    let shares: Vec<Vec<f64>> = series
        .iter()
        .map(|(_, v)| {
            let mut counts = [0usize; HIST_BINS];
            for x in v {
                counts[(((x - lo) / width) as usize).min(HIST_BINS - 1)] += 1;
            }
            counts
                .iter()
                .map(|c| 100.0 * *c as f64 / v.len().max(1) as f64)
                .collect()
        })
        .collect();
    let top = shares.iter().flatten().fold(1.0_f64, |a, b| a.max(*b)) * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("share of trials [%]")
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    for (k, ((pipeline, values), share)) in series.iter().zip(&shares).enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let steps: Vec<(f64, f64)> = share
            .iter()
            .enumerate()
            .flat_map(|(b, s)| {
                let x0 = lo + b as f64 * width;
                [(x0, *s), (x0 + width, *s)]
            })
            .collect();
        chart
            .draw_series(LineSeries::new(steps, colour.stroke_width(2)))
            .map_err(err)?
            .label(format!("{pipeline} (n = {})", values.len()))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_hold_equal_counts_in_order_of_the_parameter() {
        let make = |angle: f64, ok: bool| {
            let mut r = crate::report::tests::trial("done", None);
            r.door_angle_deg = angle;
            r.outcome = if ok {
                Outcome::Success
            } else {
                Outcome::Failure
            };
            r
        };
        let trials: Vec<TrialResult> = (0..10).map(|i| make(f64::from(i), i >= 5)).collect();
        let refs: Vec<&TrialResult> = trials.iter().collect();
        let bins = success_by(&refs, |r| Some(r.door_angle_deg), 2);
        assert_eq!(bins.len(), 2);
        assert_eq!((bins[0].successes, bins[0].trials), (0, 5));
        assert_eq!((bins[1].successes, bins[1].trials), (5, 5));
        assert!((bins[0].centre - 2.0).abs() < 1e-12 && (bins[1].centre - 7.0).abs() < 1e-12);
    }
}
