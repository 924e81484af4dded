//! The study's charts (plotters): grouped bars per test, lines over robot count.

use super::report::{group, test_label};
use super::runs::{Algorithm, Row};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Where a system sans-serif font may be (plotters draws text with
/// ab_glyph, which needs one registered; none is bundled).
const FONTS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers a font; false (charts are skipped) when none is found.
pub fn init_font() -> bool {
    for p in FONTS {
        if let Ok(bytes) = std::fs::read(p) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return true;
            }
        }
    }
    false
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn bars<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, rows: &[Row], tests: &[String], metric: &str) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let val = |t: &String, alg| {
        let g = group(rows, |r| r.experiment == "tests" && &r.scenario == t && r.is(alg));
        if metric == "time" { g.time } else { g.distance }.map_or(0.0, |x| x.0)
    };
    let max = tests
        .iter()
        .flat_map(|t| [val(t, Algorithm::Centralized), val(t, Algorithm::Distributed)])
        .fold(1.0f64, f64::max);
    let title = if metric == "time" { "Assembly time per test (steps)" } else { "Distance travelled per test (moves)" };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..tests.len() as f64 - 0.5, 0.0..max * 1.1)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(tests.len())
        .x_label_formatter(&|x| {
            // Ticks fall on the integers, one a test.
            let i = x.round();
            if (x - i).abs() > 0.01 || i < 0.0 {
                return String::new();
            }
            tests.get(i as usize).map(|t| test_label(t)).unwrap_or_default()
        })
        .draw()?;
    for (k, (alg, color)) in [(Algorithm::Centralized, BLUE), (Algorithm::Distributed, RED)].into_iter().enumerate() {
        let rects: Vec<Rectangle<(f64, f64)>> = tests
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let x0 = i as f64 - 0.4 + 0.4 * k as f64;
                Rectangle::new([(x0, 0.0), (x0 + 0.38, val(t, alg))], color.filled())
            })
            .collect();
        chart
            .draw_series(rects)?
            .label(format!("{alg:?}").to_lowercase())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], color.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn lines<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rows: &[Row],
    exp: &str,
    max_n: usize,
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let pts: Vec<(usize, f64, f64)> = (1..=max_n)
        .filter_map(|n| {
            group(rows, |r| r.experiment == exp && r.robots == n && r.is(Algorithm::Distributed))
                .time
                .map(|(m, s)| (n, m, s))
        })
        .collect();
    let ymax = pts.iter().map(|p| p.1 + p.2).fold(1.0f64, f64::max);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.5..max_n as f64 + 0.5, 0.0..ymax * 1.1)?;
    chart.configure_mesh().x_desc("robots").y_desc("assembly time (steps)").draw()?;
    chart.draw_series(LineSeries::new(pts.iter().map(|p| (p.0 as f64, p.1)), RED.stroke_width(2)))?;
    chart.draw_series(
        pts.iter().map(|p| ErrorBar::new_vertical(p.0 as f64, (p.1 - p.2).max(0.0), p.1, p.1 + p.2, RED.filled(), 8)),
    )?;
    root.present()?;
    Ok(())
}

/// Completion rate (left) and mean time of the completed runs (right)
/// over the robot failure rate, for each of `tests` and each algorithm.
fn degradation<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, rows: &[Row], tests: &[String]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let rates: Vec<f64> = std::iter::once(0.0).chain(super::runs::RATES).collect();
    let series = |t: &String, alg: Algorithm| -> Vec<(f64, f64, Option<f64>)> {
        rates
            .iter()
            .filter_map(|&rate| {
                let exp = if rate == 0.0 { "tests" } else { "failures" };
                let g = group(rows, |r| r.experiment == exp && &r.scenario == t && r.is(alg) && r.rate == rate);
                (g.runs > 0).then(|| (rate, g.complete as f64 / g.runs as f64, g.time.map(|x| x.0)))
            })
            .collect()
    };
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    let xmax = rates.last().copied().unwrap_or(0.01) * 1.05;
    let tmax = tests
        .iter()
        .flat_map(|t| [Algorithm::Centralized, Algorithm::Distributed].map(|a| series(t, a)))
        .flatten()
        .filter_map(|p| p.2)
        .fold(1.0f64, f64::max);
    let palette = [BLUE, RED, GREEN, MAGENTA, CYAN];
    let mut done = ChartBuilder::on(&left)
        .caption("Completed runs over the failure rate", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..xmax, 0.0..1.05)?;
    done.configure_mesh().x_desc("robot failure rate per step").y_desc("share completed").draw()?;
    let mut time = ChartBuilder::on(&right)
        .caption("Mean time of the completed runs", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..xmax, 0.0..tmax * 1.1)?;
    time.configure_mesh().x_desc("robot failure rate per step").y_desc("assembly time (steps)").draw()?;
    for (k, t) in tests.iter().enumerate() {
        let color = palette[k % palette.len()];
        for alg in [Algorithm::Centralized, Algorithm::Distributed] {
            let pts = series(t, alg);
            if pts.len() < 2 {
                continue;
            }
            let style = if alg == Algorithm::Distributed { color.stroke_width(2) } else { color.stroke_width(1) };
            let label = format!("{} {}", test_label(t), format!("{alg:?}").to_lowercase());
            done.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), style))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
            time.draw_series(LineSeries::new(pts.iter().filter_map(|p| p.2.map(|m| (p.0, m))), style))?;
        }
    }
    done.configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// Writes every chart as PNG and SVG into `dir`; returns the files written.
pub fn write_all(dir: &Path, rows: &[Row], tests: &[String]) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let e = |x: Box<dyn std::error::Error>| x.to_string();
    for metric in ["time", "distance"] {
        let name = format!("tests_{metric}");
        let png = dir.join(format!("{name}.png"));
        bars(BitMapBackend::new(&png, (900, 500)).into_drawing_area(), rows, tests, metric).map_err(e)?;
        let svg = dir.join(format!("{name}.svg"));
        bars(SVGBackend::new(&svg, (900, 500)).into_drawing_area(), rows, tests, metric).map_err(e)?;
        out.extend([png.display().to_string(), svg.display().to_string()]);
    }
    for (exp, n, title) in [
        ("sweep-d", 5, "Shape d (cube): time over robot count"),
        ("sweep-b", 8, "Shape b (rectangle): time over robot count"),
    ] {
        let name = exp.replace('-', "_");
        let png = dir.join(format!("{name}.png"));
        lines(BitMapBackend::new(&png, (700, 450)).into_drawing_area(), rows, exp, n, title).map_err(e)?;
        let svg = dir.join(format!("{name}.svg"));
        lines(SVGBackend::new(&svg, (700, 450)).into_drawing_area(), rows, exp, n, title).map_err(e)?;
        out.extend([png.display().to_string(), svg.display().to_string()]);
    }
    // How the algorithms degrade as failures grow, on tests 4, 5 and 7.
    let picked: Vec<String> =
        tests.iter().filter(|t| ["test4", "test5", "test7"].contains(&test_label(t).as_str())).cloned().collect();
    let png = dir.join("failures.png");
    degradation(BitMapBackend::new(&png, (1100, 450)).into_drawing_area(), rows, &picked).map_err(e)?;
    let svg = dir.join("failures.svg");
    degradation(SVGBackend::new(&svg, (1100, 450)).into_drawing_area(), rows, &picked).map_err(e)?;
    out.extend([png.display().to_string(), svg.display().to_string()]);
    Ok(out)
}
