//! The charts, drawn with plotters into SVG and PNG: error against
//! triangle count (log–log, fitted slopes in the legend) and error against
//! frame time with the Pareto front over method × tessellation.

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::combinators::LogCoord;
use plotters::prelude::*;

use super::report::{Row, asymptotic, log_log_slope, series};

/// The embedded font of the PNG charts (DejaVu Sans Mono, Bitstream Vera
/// licence, see `DejaVuSansMono.LICENSE` next to it).
const FONT: &[u8] = include_bytes!("DejaVuSansMono.ttf");

/// Chart size in pixels.
const SIZE: (u32, u32) = (1400, 700);

/// Registers the embedded font as plotters' `sans-serif` (once).
fn register_font() -> Result<(), String> {
    static REGISTERED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
                .map_err(|_| "the embedded chart font is invalid".to_owned())
        })
        .clone()
}

/// Colour of the i-th method.
fn color(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 7] = [
        RGBColor(0xd6, 0x5f, 0x0e),
        RGBColor(0x1f, 0x77, 0xb4),
        RGBColor(0x2c, 0xa0, 0x2c),
        RGBColor(0x94, 0x67, 0xbd),
        RGBColor(0x8c, 0x56, 0x4b),
        RGBColor(0xe3, 0x77, 0xc2),
        RGBColor(0x17, 0xbe, 0xcf),
    ];
    PALETTE[i % PALETTE.len()]
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Log-axis range around `values` (positive ones), padded a little.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return 0.1..10.0;
    }
    lo / 1.3..hi * 1.3
}

/// Draws both charts of `rows` as `<stem>.svg` and `<stem>.png` in `dir`.
pub(crate) fn draw_all(dir: &Path, rows: &[Row], methods: &[&str]) -> Result<(), String> {
    register_font()?;
    for stem in ["chart-error-vs-triangles", "chart-error-vs-time"] {
        let svg = dir.join(format!("{stem}.svg"));
        let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
        draw_generic(&root, rows, methods, stem)?;
        root.present().map_err(err)?;
        drop(root);
        let png = dir.join(format!("{stem}.png"));
        let root = BitMapBackend::new(&png, SIZE).into_drawing_area();
        draw_generic(&root, rows, methods, stem)?;
        root.present().map_err(err)?;
    }
    Ok(())
}

/// One chart, by file stem, on any backend.
fn draw_generic<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[Row],
    methods: &[&str],
    stem: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    if stem == "chart-error-vs-triangles" {
        draw_error_vs_triangles(root, rows, methods)
    } else {
        draw_error_vs_time(root, rows, methods)
    }
}

/// One panel of the triangle chart: axis name, the metric, whether to draw
/// the 1-code line.
type Panel = (&'static str, fn(&Row) -> f64, bool);

/// Two panels against triangle count, log–log: interior linear RMSE (left)
/// and interior sRGB-code RMSE with the 1-code line (right); one line per
/// method and family (lat-long solid, icosphere dashed and lighter), the
/// fitted slope in the legend.
fn draw_error_vs_triangles<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[Row],
    methods: &[&str],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let root = root
        .titled(
            "Interior error vs triangles, unit sphere vs analytic truth \
(256², 16 spp; slopes fitted from 900 triangles)",
            ("sans-serif", 20),
        )
        .map_err(err)?;
    let panels = root.split_evenly((1, 2));
    let metrics: [Panel; 2] = [
        (
            "interior linear RMSE",
            |r| r.metrics.interior_linear_rmse,
            false,
        ),
        (
            "interior RMSE, sRGB 8-bit codes",
            |r| r.metrics.interior_code_rmse,
            true,
        ),
    ];
    for (panel, (name, metric, one_code)) in panels.iter().zip(metrics) {
        draw_triangles_panel(panel, rows, methods, name, metric, one_code)?;
    }
    Ok(())
}

fn draw_triangles_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    rows: &[Row],
    methods: &[&str],
    name: &str,
    metric: fn(&Row) -> f64,
    one_code: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let spheres: Vec<&Row> = rows.iter().filter(|r| r.family != "model").collect();
    let x = log_range(spheres.iter().map(|r| r.triangles as f64));
    let y = log_range(spheres.iter().map(|r| metric(r)));
    let mut chart = log_log_axes(
        ChartBuilder::on(area),
        Axes {
            x: x.clone(),
            y,
            x_desc: "triangles",
            y_desc: name,
            x_labels: None,
        },
    )?;
    for (i, &method) in methods.iter().enumerate() {
        for (family, dashed) in [("lat-long", false), ("icosphere", true)] {
            let c = if dashed {
                color(i).mix(0.55)
            } else {
                color(i).mix(1.0)
            };
            let points: Vec<(f64, f64)> = series(rows, family, method)
                .iter()
                .map(|r| (r.triangles as f64, metric(r)))
                .filter(|p| p.1 > 0.0)
                .collect();
            if points.is_empty() {
                continue;
            }
            let slope = log_log_slope(&asymptotic(&points))
                .map_or_else(|| "–".to_owned(), |s| format!("{s:+.2}"));
            let short = if dashed { "ico" } else { "lat-long" };
            let label = format!("{method}, {short}: {slope}");
            let style = c.stroke_width(2);
            let drawn = if dashed {
                chart
                    .draw_series(DashedLineSeries::new(points.clone(), 6, 4, style))
                    .map_err(err)?
            } else {
                chart
                    .draw_series(LineSeries::new(points.clone(), style))
                    .map_err(err)?
            };
            drawn.label(label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(2))
            });
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(err)?;
        }
    }
    if one_code {
        chart
            .draw_series(LineSeries::new(
                [(x.start, 1.0), (x.end, 1.0)],
                BLACK.mix(0.5).stroke_width(1),
            ))
            .map_err(err)?
            .label("1 code")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], BLACK.mix(0.5)));
    }
    draw_legend(&mut chart)
}

/// The axes of a log–log panel.
struct Axes<'a> {
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &'a str,
    y_desc: &'a str,
    /// How many x labels to aim for (plotters' default when `None`).
    x_labels: Option<usize>,
}

/// The log–log chart every panel draws on: margins, label areas, axis
/// names and label formats in one place.
fn log_log_axes<'a, 'b, DB: DrawingBackend>(
    mut builder: ChartBuilder<'a, 'b, DB>,
    axes: Axes<'_>,
) -> Result<LogLogChart<'a, DB>, String>
where
    DB::ErrorType: 'static,
{
    let mut chart = builder
        .margin(12)
        .x_label_area_size(46)
        .y_label_area_size(70)
        .build_cartesian_2d(axes.x.log_scale(), axes.y.log_scale())
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(axes.x_desc)
        .y_desc(axes.y_desc)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v}"))
        .label_style(("sans-serif", 14));
    if let Some(n) = axes.x_labels {
        mesh.x_labels(n);
    }
    mesh.draw().map_err(err)?;
    Ok(chart)
}

/// A chart on log axes in both directions.
type LogLogChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// The legend box, upper right, of every panel.
fn draw_legend<'a, DB: DrawingBackend + 'a>(chart: &mut LogLogChart<'a, DB>) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// The lower-left staircase of (time, error) points: a point is on the
/// front when no other point is both faster and more accurate.
pub(crate) fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<(f64, f64)> = points.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|last| p.1 < last.1) {
            front.push(p);
        }
    }
    front
}

/// Interior code RMSE against single-thread frame time (512², 1 spp),
/// every lat-long point per method, and the Pareto front over all of them.
fn draw_error_vs_time<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[Row],
    methods: &[&str],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let timed: Vec<&Row> = rows
        .iter()
        .filter(|r| r.family == "lat-long" && !r.ms.is_empty())
        .collect();
    let x = log_range(timed.iter().map(|r| r.ms[0]));
    // Start at a decade so that the log axis labels every step below 10.
    let x = 10f64.powf((x.start * 1.3).log10().floor())..x.end;
    let y = log_range(timed.iter().map(|r| r.metrics.interior_code_rmse));
    let mut builder = ChartBuilder::on(root);
    builder.caption(
        "Error vs frame time (lat-long sphere; time at 512², 1 spp, 1 thread)",
        ("sans-serif", 22),
    );
    let mut chart = log_log_axes(
        builder,
        Axes {
            x,
            y,
            x_desc: "frame time, ms (fastest of the point's frames)",
            y_desc: "interior RMSE, sRGB 8-bit codes",
            x_labels: Some(30),
        },
    )?;
    let mut all = Vec::new();
    for (i, &method) in methods.iter().enumerate() {
        let c = color(i);
        let points: Vec<(f64, f64)> = series(rows, "lat-long", method)
            .iter()
            .filter(|r| !r.ms.is_empty() && r.metrics.interior_code_rmse > 0.0)
            .map(|r| (r.ms[0], r.metrics.interior_code_rmse))
            .collect();
        all.extend_from_slice(&points);
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 4, c.filled())))
            .map_err(err)?
            .label(method.to_owned())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
    }
    let front = pareto_front(&all);
    chart
        .draw_series(LineSeries::new(front, BLACK.stroke_width(2)))
        .map_err(err)?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], BLACK.stroke_width(2)));
    draw_legend(&mut chart)
}
