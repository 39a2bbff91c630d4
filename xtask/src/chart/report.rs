//! Measured points, their metrics, the CSV, fitted slopes, the
//! triangles-to-1-code table and the ratchet comparison.

use std::fmt::Write as _;

use lucerna_shading::{Frame, srgb8};
use lucerna_trace::{TraceImage, difference};

/// One measured point: a case shaded by one variant.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Row {
    /// Case family (`lat-long`, `icosphere`, `model`).
    pub family: String,
    /// Case name.
    pub case: String,
    /// Family parameter (N, level, 0).
    pub param: u32,
    /// Triangles in the mesh.
    pub triangles: usize,
    /// Variant name.
    pub method: String,
    /// The accuracy metrics.
    pub metrics: Metrics,
    /// The point's frame time per thread count (ms): the fastest of the
    /// timed frames (see `sweep::time_case`); empty without timing.
    pub ms: Vec<f64>,
    /// The median of the same frames per thread count (ms): with `ms`, the
    /// point's spread; empty without timing (and in CSVs from before it).
    pub ms_median: Vec<f64>,
    /// `adaptive` only: the shares (0–1) of the triangles it decided (those
    /// with a visible sample in the accuracy render) that it gave flat,
    /// Gouraud and Phong.
    pub shares: Option<[f64; 3]>,
    /// `adaptive` only, with timing: the same shares of one more frame at
    /// the timing size (1 sample per pixel), the frame that `ms` times. Its
    /// route can differ from the accuracy render's (the route follows the
    /// triangles' size in target pixels: see [`Row::timed_all_per_pixel`]);
    /// `None` without timing (and in CSVs from before it).
    pub timed_shares: Option<[f64; 3]>,
}

impl Row {
    /// The shares of `frame`'s adaptive counts, if it has them.
    pub fn shares_of(frame: &Frame) -> Option<[f64; 3]> {
        frame.adaptive_counts.map(Row::shares_of_counts)
    }

    /// Adaptive's flat / Gouraud / Phong triangle counts as shares.
    pub fn shares_of_counts(counts: [u64; 3]) -> [f64; 3] {
        let total = counts.iter().sum::<u64>().max(1) as f64;
        counts.map(|c| c as f64 / total)
    }

    /// Whether the timed frame lit every pixel per pixel (no triangle flat
    /// or Gouraud: Phong's image, through Phong's resolve when the estimate
    /// routed it there) while the accuracy render did not: its error is then
    /// not the timed frame's.
    pub fn timed_all_per_pixel(&self) -> bool {
        let saved = |s: Option<[f64; 3]>| s.map(|s| s[0] + s[1]);
        saved(self.timed_shares) == Some(0.0) && saved(self.shares).is_some_and(|s| s > 0.0)
    }
}

/// The accuracy metrics of one image against its truth.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Metrics {
    /// Interior pixels (all samples hit in both images).
    pub interior_pixels: usize,
    /// Interior linear RMSE.
    pub interior_linear_rmse: f64,
    /// Interior sRGB 8-bit code RMSE.
    pub interior_code_rmse: f64,
    /// Interior maximum code error.
    pub interior_code_max: u8,
    /// Share of interior pixels more than 2 codes off.
    pub interior_share_over_2: f64,
    /// All-pixel code RMSE.
    pub code_rmse: f64,
    /// All-pixel PSNR in dB (8-bit codes; 99 dB caps an exact match).
    pub psnr_db: f64,
    /// All-pixel mean FLIP (67 pixels per degree).
    pub mean_flip: f64,
}

/// Largest PSNR reported (identical images).
const PSNR_CAP_DB: f64 = 99.0;

/// The truth's linear image as packed 8-bit sRGB RGB bytes.
pub(crate) fn truth_srgb8(truth: &TraceImage) -> Vec<u8> {
    truth
        .linear
        .as_slice()
        .iter()
        .flat_map(|c| [srgb8(c.x), srgb8(c.y), srgb8(c.z)])
        .collect()
}

/// Mean FLIP (nv-flip, default pixels per degree) of `test` against
/// `reference`, both packed RGB8 images of `width × height`.
pub(crate) fn mean_flip(width: u32, height: u32, reference: &[u8], test: &[u8]) -> f64 {
    let map = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(width, height, reference),
        nv_flip::FlipImageRgb8::with_data(width, height, test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    f64::from(nv_flip::FlipPool::from_image(&map).mean())
}

/// Compares a rasterized frame (with its linear image) against the truth;
/// interior = the truth's all-hit mask AND the rasterizer's `coverage`.
pub(crate) fn measure(
    truth: &TraceImage,
    frame: &Frame,
    coverage: &[bool],
) -> Result<Metrics, String> {
    let linear = frame
        .linear
        .as_ref()
        .ok_or("the accuracy render has no linear frame (ssaa must be > 1)")?;
    let interior: Vec<bool> = truth
        .interior_mask()
        .iter()
        .zip(coverage)
        .map(|(&a, &b)| a && b)
        .collect();
    let d = difference(&truth.linear, linear, &interior).map_err(|e| e.to_string())?;
    let mean_flip = mean_flip(
        truth.linear.width(),
        truth.linear.height(),
        &truth_srgb8(truth),
        &frame.rgb8_bytes(),
    );
    let psnr_db = if d.code_rmse > 0.0 {
        (20.0 * (255.0 / d.code_rmse).log10()).min(PSNR_CAP_DB)
    } else {
        PSNR_CAP_DB
    };
    Ok(Metrics {
        interior_pixels: d.interior_pixels,
        interior_linear_rmse: d.interior_linear_rmse,
        interior_code_rmse: d.interior_code_rmse,
        interior_code_max: d.interior_code_max,
        interior_share_over_2: d.interior_share_over_2_codes,
        code_rmse: d.code_rmse,
        psnr_db,
        mean_flip,
    })
}

/// The CSV header (one row per [`Row`]).
pub(crate) const CSV_HEADER: &str = "family,case,param,triangles,method,interior_pixels,\
interior_linear_rmse,interior_code_rmse,interior_code_max,interior_share_over_2,\
code_rmse,psnr_db,mean_flip,ms_1_thread,ms_2_threads,adaptive_flat,adaptive_gouraud,adaptive_phong,\
ms_1_thread_median,ms_2_threads_median,timed_adaptive_flat,timed_adaptive_gouraud,\
timed_adaptive_phong";

/// The field counts of the headers [`from_csv`] reads: [`CSV_HEADER`] and
/// the prefixes of it that earlier versions wrote (before the timed
/// frame's adaptive shares, before the median times, before the adaptive
/// shares).
const READ_FIELD_COUNTS: [usize; 4] = [23, 20, 18, 15];

/// The rows as CSV (times empty where not measured).
pub(crate) fn to_csv(rows: &[Row]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for r in rows {
        let m = &r.metrics;
        let ms = |i: usize| r.ms.get(i).map_or(String::new(), |v| format!("{v:.3}"));
        let median = |i: usize| {
            r.ms_median
                .get(i)
                .map_or(String::new(), |v| format!("{v:.3}"))
        };
        let share = |shares: Option<[f64; 3]>, i: usize| {
            shares.map_or(String::new(), |s| format!("{:.4}", s[i]))
        };
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{:.6e},{:.4},{},{:.5},{:.4},{:.2},{:.6},{},{},{},{},{},{},{},{},{},{}",
            r.family,
            r.case,
            r.param,
            r.triangles,
            r.method,
            m.interior_pixels,
            m.interior_linear_rmse,
            m.interior_code_rmse,
            m.interior_code_max,
            m.interior_share_over_2,
            m.code_rmse,
            m.psnr_db,
            m.mean_flip,
            ms(0),
            ms(1),
            share(r.shares, 0),
            share(r.shares, 1),
            share(r.shares, 2),
            median(0),
            median(1),
            share(r.timed_shares, 0),
            share(r.timed_shares, 1),
            share(r.timed_shares, 2),
        );
    }
    out
}

/// Parses [`to_csv`] output back (for the ratchet and the table).
pub(crate) fn from_csv(text: &str) -> Result<Vec<Row>, String> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let fields = lines
        .next()
        .map(str::trim)
        .and_then(|h| {
            let n = h.split(',').count();
            (READ_FIELD_COUNTS.contains(&n) && CSV_HEADER.split(',').take(n).eq(h.split(',')))
                .then_some(n)
        })
        .ok_or("unexpected CSV header")?;
    lines
        .enumerate()
        .map(|(i, line)| {
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != fields {
                return Err(format!(
                    "line {}: {} fields, expected {fields}",
                    i + 2,
                    f.len()
                ));
            }
            let num = |k: usize| -> Result<f64, String> {
                f[k].trim()
                    .parse::<f64>()
                    .map_err(|e| format!("line {}, field {}: {e}", i + 2, k + 1))
            };
            let ms = [13, 14]
                .into_iter()
                .filter(|&k| !f[k].trim().is_empty())
                .map(num)
                .collect::<Result<Vec<_>, _>>()?;
            let ms_median = if fields >= 20 {
                [18, 19]
                    .into_iter()
                    .filter(|&k| !f[k].trim().is_empty())
                    .map(num)
                    .collect::<Result<Vec<_>, _>>()?
            } else {
                Vec::new()
            };
            let shares = if fields >= 18 && !f[15].trim().is_empty() {
                Some([num(15)?, num(16)?, num(17)?])
            } else {
                None
            };
            let timed_shares = if fields >= 23 && !f[20].trim().is_empty() {
                Some([num(20)?, num(21)?, num(22)?])
            } else {
                None
            };
            Ok(Row {
                family: f[0].to_owned(),
                case: f[1].to_owned(),
                param: num(2)? as u32,
                triangles: num(3)? as usize,
                method: f[4].to_owned(),
                metrics: Metrics {
                    interior_pixels: num(5)? as usize,
                    interior_linear_rmse: num(6)?,
                    interior_code_rmse: num(7)?,
                    interior_code_max: num(8)? as u8,
                    interior_share_over_2: num(9)?,
                    code_rmse: num(10)?,
                    psnr_db: num(11)?,
                    mean_flip: num(12)?,
                },
                ms,
                ms_median,
                shares,
                timed_shares,
            })
        })
        .collect()
}

/// The rows of one family and method, by triangle count.
pub(crate) fn series<'a>(rows: &'a [Row], family: &str, method: &str) -> Vec<&'a Row> {
    let mut s: Vec<&Row> = rows
        .iter()
        .filter(|r| r.family == family && r.method == method)
        .collect();
    s.sort_by_key(|r| r.triangles);
    s
}

/// Least-squares slope of log(y) against log(x) over the positive points
/// (`None` with fewer than two).
pub(crate) fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let (mx, my) = (
        logs.iter().map(|p| p.0).sum::<f64>() / n,
        logs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Smallest triangle count of the points a convergence slope is fitted to:
/// below it the coarse meshes are not yet in the asymptotic regime (the
/// lat-long N ≥ 16, icosphere level ≥ 3).
pub(crate) const SLOPE_FROM_TRIANGLES: f64 = 900.0;

/// The points with at least [`SLOPE_FROM_TRIANGLES`] triangles.
pub(crate) fn asymptotic(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points
        .iter()
        .copied()
        .filter(|p| p.0 >= SLOPE_FROM_TRIANGLES)
        .collect()
}

/// The triangle count at which `error` first drops to `target`, by
/// log–log interpolation between the two sweep points around the crossing
/// (`None` if it never does; the first point if it starts below).
pub(crate) fn triangles_to_reach(points: &[(f64, f64)], target: f64) -> Option<f64> {
    let first = points.first()?;
    if first.1 <= target {
        return Some(first.0);
    }
    points.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        (y1 <= target && y0 > target && y1 > 0.0).then(|| {
            let t = (y0.ln() - target.ln()) / (y0.ln() - y1.ln());
            (x0.ln() + t * (x1.ln() - x0.ln())).exp()
        })
    })
}

/// A ratchet failure: one metric of one point grew past the tolerance.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Regression {
    /// `case/method`.
    pub point: String,
    /// Metric name.
    pub metric: &'static str,
    /// Committed value.
    pub baseline: f64,
    /// Measured value.
    pub measured: f64,
}

/// Slack below which a growth is never a regression (absolute, so that a
/// metric near zero does not fail on rounding).
const RATCHET_FLOOR: f64 = 1e-6;

/// Compares measured rows against baseline rows (matched by case and
/// method): every interior code RMSE, interior linear RMSE and mean FLIP
/// may grow at most by `tolerance` (0.1 = 10 %). A baseline point with no
/// measured row is a regression too.
pub(crate) fn ratchet(baseline: &[Row], measured: &[Row], tolerance: f64) -> Vec<Regression> {
    let mut out = Vec::new();
    for b in baseline {
        let point = format!("{}/{}", b.case, b.method);
        let Some(m) = measured
            .iter()
            .find(|m| m.case == b.case && m.method == b.method)
        else {
            out.push(Regression {
                point,
                metric: "missing",
                baseline: 0.0,
                measured: f64::NAN,
            });
            continue;
        };
        let checks = [
            (
                "interior_code_rmse",
                b.metrics.interior_code_rmse,
                m.metrics.interior_code_rmse,
            ),
            (
                "interior_linear_rmse",
                b.metrics.interior_linear_rmse,
                m.metrics.interior_linear_rmse,
            ),
            ("mean_flip", b.metrics.mean_flip, m.metrics.mean_flip),
        ];
        for (metric, base, value) in checks {
            if value.is_nan() || value > base * (1.0 + tolerance) + RATCHET_FLOOR {
                out.push(Regression {
                    point: point.clone(),
                    metric,
                    baseline: base,
                    measured: value,
                });
            }
        }
    }
    out
}

/// Formats a triangle count for the table (`—` when never reached).
fn triangles_cell(t: Option<f64>) -> String {
    t.map_or_else(|| "not reached".to_owned(), |t| format!("{:.0}", t))
}

/// `docs/accuracy-table.md`: triangles each method needs for 1 code
/// interior RMSE (and mean FLIP 0.01) per family, the fitted slopes, and
/// the N = 32 row.
pub(crate) fn accuracy_table(
    rows: &[Row],
    methods: &[&str],
    how: &str,
    machine: &str,
    timing: &str,
) -> String {
    let mut out = String::from("# Speed against accuracy: the table\n\n");
    let _ = writeln!(
        out,
        "Generated by `{how}` (accuracy notes §2.1 / §6(2): unit sphere, camera (0, 0, 3.5), \
fov 35°, point light (2.5, 2.5, 3) of 1.6 with attenuation (1, 0.09, 0.032), albedo \
(1, 0.55, 0.3), ka 0.08, kd 0.7, ks 0.5, exponent 60 on r·v, 256², 4 × 4 samples, box \
filter in linear light, sRGB 8-bit). The light's ambient colour is 1 (so the ambient term is 0.08 · albedo) and its diffuse and \
specular colours 1.6, as in `lucerna_trace::protocol`. Interior = pixels whose 16 samples all hit in both \
images. Triangle counts at the threshold are log–log interpolated between sweep points; slopes are \
least-squares fits of log error against log triangles over the points with ≥ 900 triangles. \
`flat` lights a face with the mean of its vertex normals (the seed's rule, the default), \
`flat-geometric` with its geometric normal (the notes' rule). Lat-long spheres have their \
poles on the x axis, the orientation that reproduces the notes' table (with poles on y, \
Gouraud at N = 32 is 1.53 codes instead of 1.24). \
Full data: `docs/chart.csv`.\n"
    );
    let _ = writeln!(
        out,
        "Times: a point's time is the fastest of {timing}, 1 sample per pixel, in a local \
rayon pool of 1 (or 2) threads, after one warm-up frame of each method; the methods of a case \
are timed interleaved, one frame of each per round, each round starting one method later, so \
that a burst of load from other work hits every method alike. `docs/chart.csv` has the median \
of the same frames beside the fastest (`ms_*_median`): their gap is the point's spread. \
Machine: {machine}. The errors are deterministic; the times are not.\n"
    );
    out.push_str("## Triangles needed\n\n| family | method | interior RMSE ≤ 1 code | mean FLIP ≤ 0.01 | slope of interior code RMSE | slope of interior linear RMSE | slope of mean FLIP |\n|---|---|---|---|---|---|---|\n");
    for family in ["lat-long", "icosphere"] {
        for &method in methods {
            let s = series(rows, family, method);
            if s.is_empty() {
                continue;
            }
            let pts = |f: fn(&Row) -> f64| -> Vec<(f64, f64)> {
                s.iter().map(|r| (r.triangles as f64, f(r))).collect()
            };
            let code = pts(|r| r.metrics.interior_code_rmse);
            let flip = pts(|r| r.metrics.mean_flip);
            let linear = pts(|r| r.metrics.interior_linear_rmse);
            let slope = |p: &[(f64, f64)]| {
                log_log_slope(&asymptotic(p)).map_or_else(|| "–".to_owned(), |s| format!("{s:.2}"))
            };
            let _ = writeln!(
                out,
                "| {family} | {method} | {} | {} | {} | {} | {} |",
                triangles_cell(triangles_to_reach(&code, 1.0)),
                triangles_cell(triangles_to_reach(&flip, 0.01)),
                slope(&code),
                slope(&linear),
                slope(&flip),
            );
        }
    }
    out.push_str(
        "\nReference (accuracy notes §2.1, their own rasterizer): Phong ≈ 530–960 triangles, \
Gouraud ≈ 9 k, flat ≈ 36 k; slopes about −1 (Phong), −0.8 to −1 (Gouraud), −0.6 (flat).\n",
    );
    out.push_str("\n## Every point at N = 32 (3 968 triangles) and the models\n\n| case | triangles | method | interior code RMSE | interior max | share > 2 codes | interior linear RMSE | all-px code RMSE | PSNR dB | mean FLIP | ms, 1 thread | ms, 2 threads |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in rows
        .iter()
        .filter(|r| r.case == "lat-long-32" || r.family == "model")
    {
        let m = &r.metrics;
        let ms = |i: usize| r.ms.get(i).map_or("–".to_owned(), |v| format!("{v:.1}"));
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.3} | {} | {:.2} % | {:.2e} | {:.2} | {:.1} | {:.4} | {} | {} |",
            r.case,
            r.triangles,
            r.method,
            m.interior_code_rmse,
            m.interior_code_max,
            100.0 * m.interior_share_over_2,
            m.interior_linear_rmse,
            m.code_rmse,
            m.psnr_db,
            m.mean_flip,
            ms(0),
            ms(1),
        );
    }
    out.push_str(&adaptive_section(rows));
    out.push_str(
        "\nExpected magnitudes at N = 32 (accuracy notes §6(2).7, ratcheted in \
`cargo test -p xtask`): Phong ≤ 0.30 code interior RMSE, Gouraud ≤ 1.4, flat ≤ 3.6.\n\n\
Model rows compare against the ray cast of the *same* mesh (interpolated normals), so they \
measure interpolation and rasterization error only, not tessellation error.\n",
    );
    out
}

/// The points an `adaptive` row is weighed against: the same family's
/// points of `method` (for a model, only its own mesh).
fn peers<'a>(rows: &'a [Row], of: &'a Row, method: &'a str) -> impl Iterator<Item = &'a Row> {
    rows.iter().filter(move |p| {
        p.method == method
            && if of.family == "model" {
                p.case == of.case
            } else {
                p.family == of.family
            }
    })
}

/// The adaptive method's section of the table: per case its shares, its
/// error and time beside Phong's and Gouraud's on the same mesh, and the two
/// goals of issue 6 checked against the sweep: faster than the fastest Phong
/// point at least as accurate ("equal error"), more accurate than the most
/// accurate Gouraud point at most as slow ("equal time"); 1-thread times.
pub(crate) fn adaptive_section(rows: &[Row]) -> String {
    let mut out = String::from(
        "\n## The adaptive method against Phong and Gouraud\n\n\
Shares: of the triangles adaptive decided (those with a visible sample), the flat / Gouraud / \
Phong split, first in the accuracy render (the frame the error is measured on), then in the \
timed frame (512², 1 sample per pixel: the frame the ms are of). The route follows the \
triangles' size in target pixels and a sampled estimate of what it saves, so the two frames \
can take different routes: † marks a case whose timed frame lit every triangle per pixel \
(Phong's image, through Phong's resolve) while its accuracy render did not, so its error and \
its time are of different routes. Error: interior code RMSE; ms: 1 thread, 512², the fastest \
of the point's frames. \
\"Phong at equal error\": the fastest Phong point of the same family (a model: the same mesh) \
whose error is at most adaptive's; \"Gouraud at equal time\": the most accurate Gouraud point \
no slower than adaptive. A verdict is only as good as the times: see the load above.\n\n\
| case | triangles | flat / Gouraud / Phong: accuracy render; timed frame | adaptive error, ms | Phong error, ms | Gouraud error, ms | Phong at equal error | faster? | Gouraud at equal time | more accurate? |\n\
|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let (mut faster, mut clearly_faster, mut sharper, mut timed) = (0, 0, 0, 0);
    let mut differing = Vec::new();
    for r in rows.iter().filter(|r| r.method == "adaptive") {
        let error = r.metrics.interior_code_rmse;
        let point = |p: Option<&Row>| {
            p.map_or_else(
                || "–".to_owned(),
                |p| {
                    let ms = p.ms.first().map_or("–".to_owned(), |v| format!("{v:.1}"));
                    format!("{:.3}, {ms}", p.metrics.interior_code_rmse)
                },
            )
        };
        let same = |method: &str| rows.iter().find(|p| p.case == r.case && p.method == method);
        let percent = |shares: Option<[f64; 3]>| {
            shares.map_or("–".to_owned(), |s| {
                format!(
                    "{:.0} / {:.0} / {:.0} %",
                    100.0 * s[0],
                    100.0 * s[1],
                    100.0 * s[2]
                )
            })
        };
        let mut shares = percent(r.shares);
        if r.timed_shares.is_some() {
            let _ = write!(shares, "; {}", percent(r.timed_shares));
        }
        if r.timed_all_per_pixel() {
            shares.push_str(" †");
            differing.push(r.case.as_str());
        }
        let (equal_error, equal_time) = match r.ms.first() {
            Some(&ms) => {
                timed += 1;
                let phong = peers(rows, r, "phong")
                    .filter(|p| p.metrics.interior_code_rmse <= error && !p.ms.is_empty())
                    .min_by(|a, b| a.ms[0].total_cmp(&b.ms[0]));
                let gouraud = peers(rows, r, "gouraud")
                    .filter(|p| p.ms.first().is_some_and(|&t| t <= ms))
                    .min_by(|a, b| {
                        a.metrics
                            .interior_code_rmse
                            .total_cmp(&b.metrics.interior_code_rmse)
                    });
                let phong_cell = phong.map_or(("none".to_owned(), "–"), |p| {
                    let win = ms < p.ms[0];
                    faster += usize::from(win);
                    // Beyond the spread: even adaptive's median frame wins.
                    clearly_faster +=
                        usize::from(r.ms_median.first().is_some_and(|&m| m < p.ms[0]));
                    (
                        format!("{} ({:.1} ms)", p.case, p.ms[0]),
                        if win { "yes" } else { "no" },
                    )
                });
                let gouraud_cell = match gouraud {
                    Some(g) => {
                        let win = error < g.metrics.interior_code_rmse;
                        sharper += usize::from(win);
                        (
                            format!("{} ({:.3})", g.case, g.metrics.interior_code_rmse),
                            if win { "yes" } else { "no" },
                        )
                    }
                    None => {
                        // No Gouraud point is that fast: adaptive wins on time.
                        sharper += 1;
                        ("none as fast".to_owned(), "yes")
                    }
                };
                (phong_cell, gouraud_cell)
            }
            None => (("–".to_owned(), "–"), ("–".to_owned(), "–")),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {shares} | {} | {} | {} | {} | {} | {} | {} |",
            r.case,
            r.triangles,
            point(Some(r)),
            point(same("phong")),
            point(same("gouraud")),
            equal_error.0,
            equal_error.1,
            equal_time.0,
            equal_time.1,
        );
    }
    if timed > 0 {
        let _ = writeln!(
            out,
            "\nAdaptive is faster than Phong at equal error on {faster} of {timed} points (on \
{clearly_faster} of them even its median frame beats Phong's fastest) and more accurate than \
Gouraud at equal time on {sharper} of {timed}."
        );
    }
    if !differing.is_empty() {
        let _ = writeln!(
            out,
            "\n† The timed frame lit every triangle per pixel while the accuracy render split or \
deferred it: {}. Their adaptive error is the accuracy render's route, their time Phong's resolve \
plus the estimate.",
            differing.join(", ")
        );
    }
    out
}
