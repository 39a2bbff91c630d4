//! `cargo xtask chart`: speed against accuracy (issue 6, accuracy notes
//! §2.1 and §6(2)).
//!
//! Sweeps the lat-long sphere (N ∈ {4 … 192}) and the icosphere (levels
//! 1–6) against the analytic sphere, and three models (a tilted torus mesh,
//! the Kenney taxi and the Utah teapot) against the ray cast of the same
//! mesh, for every
//! [`sweep::VARIANTS`] entry; measures interior and all-pixel error and the
//! frame time at 1 and 2 threads (the fastest of 15 frames, the methods
//! interleaved frame by frame: [`sweep::time_case`]); writes `docs/chart.csv`, the charts
//! (`docs/chart-error-vs-triangles.{svg,png}`,
//! `docs/chart-error-vs-time.{svg,png}`) and `docs/accuracy-table.md`.
//!
//! `--baseline` instead rewrites `docs/chart-baseline.csv`, the small
//! ratchet sweep that `cargo test -p xtask` recomputes.

mod plot;
mod report;
mod sweep;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};
use std::time::Instant;

use report::{Row, accuracy_table, measure, to_csv};
use sweep::{Plan, Protocol, Truth, VARIANTS, render_options};

/// The ratchet sweep: N = 16 and 32 at the full protocol (256², 4 × 4
/// samples), no timing (a second or two in the dev profile).
pub(crate) fn ratchet_plan() -> Plan {
    Plan {
        protocol: Protocol::FULL,
        lat_long: vec![16, 32],
        icosphere: Vec::new(),
        models: false,
        timing: None,
    }
}

/// The workspace root (the parent of the xtask crate).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Runs `plan`: every case × variant, in order, with progress on stderr
/// when `verbose`.
pub(crate) fn run_sweep(plan: &Plan, root: &Path, verbose: bool) -> Result<Vec<Row>, String> {
    let cases = plan.cases(root)?;
    let mut analytic_truth = None;
    let mut rows = Vec::new();
    for case in &cases {
        let start = Instant::now();
        let owned;
        let truth = match case.truth {
            Truth::AnalyticSphere => {
                if analytic_truth.is_none() {
                    analytic_truth = Some(case.truth_image(plan.protocol)?);
                }
                analytic_truth.as_ref().ok_or("no analytic truth")?
            }
            Truth::SameMesh => {
                owned = case.truth_image(plan.protocol)?;
                &owned
            }
        };
        let coverage = case.raster_coverage(plan.protocol);
        let scene = case.scene();
        let options = render_options(plan.protocol);
        let times = match &plan.timing {
            Some(timing) => sweep::time_case(&scene, VARIANTS, timing)?,
            None => vec![Vec::new(); VARIANTS.len()],
        };
        for (variant, time) in VARIANTS.iter().zip(&times) {
            let frame = (variant.render)(&scene, &options);
            // The timed frames' own shares: their route follows the
            // triangles' size at the timing size, which can differ from the
            // accuracy render's.
            let timed_shares = time
                .first()
                .and_then(|t| t.adaptive_counts)
                .map(Row::shares_of_counts);
            let metrics = measure(truth, &frame, &coverage)?;
            rows.push(Row {
                family: case.family.to_owned(),
                case: case.name.clone(),
                param: case.param,
                triangles: case.mesh.triangle_count(),
                method: variant.name.to_owned(),
                metrics,
                ms: time.iter().map(|t| t.min).collect(),
                ms_median: time.iter().map(|t| t.median).collect(),
                shares: Row::shares_of(&frame),
                timed_shares,
            });
        }
        if verbose {
            let summary: Vec<String> = rows
                .iter()
                .filter(|r| r.case == case.name)
                .map(|r| format!("{} {:.3}", r.method, r.metrics.interior_code_rmse))
                .collect();
            eprintln!(
                "  {:<14} {:>7} tris  interior code RMSE: {}  ({:.1} s)",
                case.name,
                case.mesh.triangle_count(),
                summary.join(", "),
                start.elapsed().as_secs_f64()
            );
        }
    }
    Ok(rows)
}

/// Largest relative growth of an error over the committed baseline.
pub(crate) const RATCHET_TOLERANCE: f64 = 0.10;

/// Recomputes the ratchet sweep and compares it with the committed
/// `docs/chart-baseline.csv`.
pub(crate) fn check_baseline(root: &Path) -> Result<(), String> {
    let path = root.join("docs/chart-baseline.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let baseline = report::from_csv(&text)?;
    let measured = run_sweep(&ratchet_plan(), root, false)?;
    let regressions = report::ratchet(&baseline, &measured, RATCHET_TOLERANCE);
    if regressions.is_empty() {
        eprintln!(
            "ratchet: {} points within 10 % of {}",
            baseline.len(),
            path.display()
        );
        Ok(())
    } else {
        Err(regressions
            .iter()
            .map(|r| {
                format!(
                    "{} {}: {:.6} > baseline {:.6} + 10 %",
                    r.point, r.metric, r.measured, r.baseline
                )
            })
            .collect::<Vec<_>>()
            .join("\n"))
    }
}

/// The CPU model, core count and load average at the start (Linux; a
/// plain fallback elsewhere), for the table's timing note.
fn machine_description() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_owned())
        })
        .unwrap_or_else(|| "an unknown CPU".to_owned());
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_owned))
        .map_or_else(String::new, |l| format!(", load average {l} at the start"));
    format!("{cpu} ({cores} cores available{load})")
}

/// The methods `--time-only` times, in the chart's variant names.
const TIMED_METHODS: [&str; 4] = ["flat", "gouraud", "phong", "adaptive"];

/// `--time-only`: the chart's timing of `methods` (comma-separated, of
/// [`TIMED_METHODS`]) on the cases of `plan` named in `names`
/// (comma-separated; `all`: every case), one thread, printed as a table
/// (min / median ms, adaptive's shares of the decided triangles and the
/// stage times of one more adaptive frame).
fn time_only_run(plan: &Plan, root: &Path, names: &str, methods: &str) -> Result<(), String> {
    let wanted: Vec<&str> = names.split(',').map(str::trim).collect();
    let cases: Vec<_> = plan
        .cases(root)?
        .into_iter()
        .filter(|c| wanted.contains(&"all") || wanted.contains(&c.name.as_str()))
        .collect();
    if cases.is_empty() {
        return Err(format!("no case named in `{names}`"));
    }
    let methods: Vec<&str> = methods.split(',').map(str::trim).collect();
    let variants: Vec<sweep::Variant> = TIMED_METHODS
        .iter()
        .filter(|name| methods.contains(name))
        .filter_map(|name| VARIANTS.iter().find(|v| v.name == *name).copied())
        .collect();
    if variants.is_empty() {
        return Err(format!(
            "no method of {TIMED_METHODS:?} in `{}`",
            methods.join(",")
        ));
    }
    let timing = sweep::Timing {
        threads: vec![1],
        ..plan
            .timing
            .clone()
            .unwrap_or_else(|| Plan::full().timing.expect("the full plan is timed"))
    };
    eprintln!("{}", machine_description());
    println!(
        "{:<14} {:>7}  {:>13} {:>13} {:>13} {:>13}  {:>14}  adaptive stages ms (vertex/shade/raster)",
        "case", "tris", "flat", "gouraud", "phong", "adaptive", "F/G/P %"
    );
    for case in &cases {
        let scene = case.scene();
        let times = sweep::time_case(&scene, &variants, &timing)?;
        let options = lucerna_shading::RenderOptions {
            width: timing.size,
            height: timing.size,
            ..lucerna_shading::RenderOptions::default()
        };
        let frame = lucerna_shading::render(
            &scene,
            &lucerna_shading::RenderOptions {
                method: lucerna_shading::Method::Adaptive,
                ..options
            },
        );
        let shares = Row::shares_of(&frame)
            .map(|s| {
                format!(
                    "{:.0}/{:.0}/{:.0}",
                    100.0 * s[0],
                    100.0 * s[1],
                    100.0 * s[2]
                )
            })
            .unwrap_or_default();
        let cells: Vec<String> = TIMED_METHODS
            .iter()
            .map(|name| {
                variants
                    .iter()
                    .position(|v| v.name == *name)
                    .and_then(|k| times[k].first())
                    .map_or_else(
                        || "-".to_owned(),
                        |t| format!("{:.2} ({:.2})", t.min, t.median),
                    )
            })
            .collect();
        let t = frame.timings;
        println!(
            "{:<14} {:>7}  {:>13} {:>13} {:>13} {:>13}  {:>14}  {:.2}/{:.2}/{:.2}",
            case.name,
            case.mesh.triangle_count(),
            cells[0],
            cells[1],
            cells[2],
            cells[3],
            shares,
            t.vertex_ms,
            t.shade_ms,
            t.raster_ms
        );
    }
    Ok(())
}

fn write(path: &Path, contents: &str) -> Result<(), String> {
    std::fs::write(path, contents).map_err(|e| format!("{}: {e}", path.display()))
}

const USAGE: &str = "usage: cargo xtask chart [--quick] [--no-timing] [--out DIR] [--baseline | --check | --time-only [CASES]]
  --quick      N in {4, 8, 16, 32, 64}, icosphere levels 1-4 (CI-sized)
  --time-only [CASES]
               time flat, Gouraud, Phong and adaptive on the named cases (comma-separated,
               e.g. lat-long-64,torus-48x24,teapot; absent or `all`: every case) at the
               chart's timing (512², the fastest and the median of 15 interleaved frames,
               1 thread), print the table and stop: no truth, no files
  --methods M  with --time-only: only these of flat,gouraud,phong,adaptive (comma-separated)
  --frames N   with --time-only: N timed frames per point instead of 15
  --no-timing  skip the timing renders (times left empty)
  --out DIR    write into DIR instead of docs/
  --baseline   rewrite docs/chart-baseline.csv (the ratchet of cargo test -p xtask) and stop
  --check      recompute the ratchet sweep, compare with docs/chart-baseline.csv (+10 % max) and stop";

/// Entry point of `cargo xtask chart`.
pub(crate) fn run(args: &[String]) -> Result<(), String> {
    let mut plan = Plan::full();
    let mut out = workspace_root().join("docs");
    let mut baseline = false;
    let mut check = false;
    let mut time_only: Option<String> = None;
    let mut methods = TIMED_METHODS.join(",");
    let mut frames = None;
    let mut how = String::from("cargo xtask chart");
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--quick" => {
                plan = Plan {
                    timing: plan.timing.clone(),
                    ..Plan::quick()
                };
                how.push_str(" --quick");
            }
            "--no-timing" => {
                plan.timing = None;
                how.push_str(" --no-timing");
            }
            "--out" => out = PathBuf::from(it.next().ok_or("--out needs a directory")?),
            "--baseline" => baseline = true,
            "--check" => check = true,
            "--methods" => methods = it.next().ok_or("--methods needs a list")?.clone(),
            "--frames" => {
                let n = it.next().ok_or("--frames needs a number")?;
                frames = Some(
                    n.parse::<usize>()
                        .map_err(|e| format!("--frames {n}: {e}"))?,
                );
            }
            "--time-only" => {
                let cases = match it.as_slice().first() {
                    Some(next) if !next.starts_with("--") => {
                        it.next();
                        next.clone()
                    }
                    _ => "all".to_owned(),
                };
                time_only = Some(cases);
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => return Err(format!("unknown option `{other}`\n{USAGE}")),
        }
    }
    if let Some(cases) = time_only {
        if let (Some(frames), Some(timing)) = (frames, plan.timing.as_mut()) {
            timing.frames = frames;
        }
        return time_only_run(&plan, &workspace_root(), &cases, &methods);
    }
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let root = workspace_root();
    let start = Instant::now();
    if check {
        return check_baseline(&root);
    }
    if baseline {
        let rows = run_sweep(&ratchet_plan(), &root, true)?;
        let path = out.join("chart-baseline.csv");
        write(&path, &to_csv(&rows))?;
        eprintln!(
            "wrote {} in {:.1} s",
            path.display(),
            start.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    eprintln!(
        "chart: {} lat-long + {} icosphere cases{}, {} variants, {} rayon threads",
        plan.lat_long.len(),
        plan.icosphere.len(),
        if plan.models { " + 3 models" } else { "" },
        VARIANTS.len(),
        rayon::current_num_threads()
    );
    let machine = machine_description();
    let timing = plan.timing.as_ref().map_or_else(
        || "no frames (not timed)".to_owned(),
        |t| format!("{} frames at {}²", t.frames, t.size),
    );
    let rows = run_sweep(&plan, &root, true)?;
    let methods: Vec<&str> = VARIANTS.iter().map(|v| v.name).collect();
    write(&out.join("chart.csv"), &to_csv(&rows))?;
    write(
        &out.join("accuracy-table.md"),
        &accuracy_table(&rows, &methods, &how, &machine, &timing),
    )?;
    plot::draw_all(&out, &rows, &methods)?;
    eprintln!(
        "wrote chart.csv ({} rows), accuracy-table.md and 4 charts to {} in {:.1} s",
        rows.len(),
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
