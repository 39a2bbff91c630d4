//! The chart's ratchet and the pieces it is built from.
//!
//! The ratchet recomputes the small sweep of [`super::ratchet_plan`]
//! (lat-long N = 16 and 32 at the full protocol, 256² with 4 × 4 samples)
//! and fails if an error grew more than 10 % over `docs/chart-baseline.csv`
//! or if N = 32 misses the expected magnitudes of the accuracy notes. After a deliberate
//! accuracy change, refresh it with `cargo xtask chart --baseline` (and the
//! full chart with `cargo xtask chart`) and commit both.

use super::report::{
    Metrics, Row, asymptotic, from_csv, log_log_slope, ratchet, to_csv, triangles_to_reach,
    truth_srgb8,
};
use super::{RATCHET_TOLERANCE, plot, ratchet_plan, run_sweep, workspace_root};

/// The committed ratchet baseline.
const BASELINE: &str = include_str!("../../../docs/chart-baseline.csv");

/// The committed full-protocol chart.
const CHART: &str = include_str!("../../../docs/chart.csv");

/// The expected magnitudes at N = 32 (3 968 triangles) at the full
/// protocol (accuracy notes §6(2).7): interior code RMSE per method.
const EXPECTED_AT_32: &[(&str, f64)] = &[
    ("phong", 0.30),
    ("gouraud", 1.4),
    ("flat", 3.6),
    ("flat-geometric", 3.6),
];

/// The N = 32 rows that exceed their expected magnitude, or a message for a
/// method with no row.
fn magnitude_violations(rows: &[Row]) -> Vec<String> {
    EXPECTED_AT_32
        .iter()
        .filter_map(|&(method, limit)| {
            match rows
                .iter()
                .find(|r| r.case == "lat-long-32" && r.method == method)
            {
                None => Some(format!("no lat-long-32 row for {method}")),
                Some(r) if r.metrics.interior_code_rmse > limit => Some(format!(
                    "{method}: {:.3} > {limit}",
                    r.metrics.interior_code_rmse
                )),
                Some(_) => None,
            }
        })
        .collect()
}

#[test]
fn errors_do_not_grow_over_the_committed_baseline() {
    let baseline = from_csv(BASELINE).expect("the baseline parses");
    assert_eq!(baseline.len(), 2 * super::VARIANTS.len());
    let measured = run_sweep(&ratchet_plan(), &workspace_root(), false).expect("sweep runs");
    assert_eq!(magnitude_violations(&measured), Vec::<String>::new());
    let regressions = ratchet(&baseline, &measured, RATCHET_TOLERANCE);
    assert!(
        regressions.is_empty(),
        "errors grew more than 10 % over docs/chart-baseline.csv \
         (refresh with `cargo xtask chart --baseline` if intended): {regressions:#?}"
    );
}

#[test]
fn the_ratchet_flags_a_worse_value() {
    let baseline = from_csv(BASELINE).expect("the baseline parses");
    assert!(ratchet(&baseline, &baseline, RATCHET_TOLERANCE).is_empty());
    // 11 % worse on one point fails, 9 % worse does not.
    let mut worse = baseline.clone();
    worse[1].metrics.interior_code_rmse *= 1.11;
    let flagged = ratchet(&baseline, &worse, RATCHET_TOLERANCE);
    assert_eq!(flagged.len(), 1, "{flagged:?}");
    assert_eq!(flagged[0].metric, "interior_code_rmse");
    let mut slightly = baseline.clone();
    slightly[1].metrics.interior_code_rmse *= 1.09;
    slightly[2].metrics.mean_flip *= 1.09;
    assert!(ratchet(&baseline, &slightly, RATCHET_TOLERANCE).is_empty());
    // Each metric is watched, and a point that disappears is a failure.
    let mut flip = baseline.clone();
    flip[0].metrics.mean_flip *= 1.5;
    assert_eq!(
        ratchet(&baseline, &flip, RATCHET_TOLERANCE)[0].metric,
        "mean_flip"
    );
    let mut linear = baseline.clone();
    linear[0].metrics.interior_linear_rmse = f64::NAN;
    assert_eq!(
        ratchet(&baseline, &linear, RATCHET_TOLERANCE)[0].metric,
        "interior_linear_rmse"
    );
    assert_eq!(
        ratchet(&baseline, &baseline[1..], RATCHET_TOLERANCE)[0].metric,
        "missing"
    );
}

#[test]
fn the_committed_chart_meets_the_expected_magnitudes_at_n_32() {
    let rows = from_csv(CHART).expect("docs/chart.csv parses");
    let r32 = rows
        .iter()
        .find(|r| r.case == "lat-long-32")
        .expect("N = 32");
    assert_eq!(r32.triangles, 3968);
    assert_eq!(magnitude_violations(&rows), Vec::<String>::new());
    // Negative: a Phong row at the notes' unrenormalised magnitude (1.1
    // codes at N = 32) is caught, and so is a missing method.
    let mut broken = rows.clone();
    for r in broken
        .iter_mut()
        .filter(|r| r.case == "lat-long-32" && r.method == "phong")
    {
        r.metrics.interior_code_rmse = 1.1;
    }
    assert_eq!(magnitude_violations(&broken).len(), 1);
    broken.retain(|r| r.method != "gouraud");
    assert_eq!(magnitude_violations(&broken).len(), 2);
}

#[test]
fn the_committed_chart_covers_the_whole_sweep() {
    let rows = from_csv(CHART).expect("docs/chart.csv parses");
    let full = super::sweep::Plan::full();
    let cases = full.lat_long.len() + full.icosphere.len() + 3;
    assert_eq!(rows.len(), cases * super::VARIANTS.len());
    assert!(rows.iter().all(|r| r.ms.len() == 2), "every row is timed");
    for r in &rows {
        let m = &r.metrics;
        assert!(m.interior_pixels > 1000, "{r:?}");
        assert!(m.mean_flip.is_finite() && m.interior_code_rmse.is_finite());
    }
}

#[test]
fn csv_round_trips() {
    let row = Row {
        family: "lat-long".to_owned(),
        case: "lat-long-8".to_owned(),
        param: 8,
        triangles: 224,
        method: "phong".to_owned(),
        metrics: Metrics {
            interior_pixels: 40_000,
            interior_linear_rmse: 8.2e-3,
            interior_code_rmse: 2.03,
            interior_code_max: 20,
            interior_share_over_2: 0.25,
            code_rmse: 14.0,
            psnr_db: 25.2,
            mean_flip: 0.057,
        },
        ms: vec![43.0, 22.5],
        ms_median: vec![44.5, 23.0],
        shares: None,
        timed_shares: None,
    };
    let untimed = Row {
        ms: Vec::new(),
        ms_median: Vec::new(),
        ..row.clone()
    };
    let adaptive = Row {
        method: "adaptive".to_owned(),
        shares: Some([0.25, 0.625, 0.125]),
        timed_shares: Some([0.0, 0.0, 1.0]),
        ..row.clone()
    };
    let rows = [row.clone(), untimed.clone(), adaptive.clone()];
    assert!(adaptive.timed_all_per_pixel());
    assert!(!row.timed_all_per_pixel());
    let parsed = from_csv(&to_csv(&rows)).expect("parses");
    assert_eq!(parsed, rows);
    assert!(from_csv("not,the,header\n").is_err());
    // The older headers, without the timed frame's shares (3 fields), the
    // medians (5) and the shares (8), still read: the last fields of every
    // line dropped.
    let old = |dropped: usize| -> String {
        to_csv(std::slice::from_ref(&row))
            .lines()
            .map(|l| l.rsplitn(dropped + 1, ',').last().unwrap_or(l).to_owned() + "\n")
            .collect()
    };
    assert_eq!(
        from_csv(&old(3)).expect("old header parses"),
        vec![row.clone()]
    );
    let without_medians = Row {
        ms_median: Vec::new(),
        ..row.clone()
    };
    for dropped in [5, 8] {
        assert_eq!(
            from_csv(&old(dropped)).expect("old header parses"),
            vec![without_medians.clone()]
        );
    }
}

/// The adaptive table says which frame its shares are of, and marks a case
/// whose timed frame lit everything per pixel while its accuracy render
/// did not (the frames' routes differ); a case whose two frames both split,
/// or both lit everything per pixel, is not marked.
#[test]
fn the_adaptive_table_marks_a_timed_frame_of_another_route() {
    let row = |case: &str, method: &str, shares, timed_shares| Row {
        family: "model".to_owned(),
        case: case.to_owned(),
        param: 0,
        triangles: 1816,
        method: method.to_owned(),
        metrics: Metrics::default(),
        ms: vec![3.5],
        ms_median: vec![3.6],
        shares,
        timed_shares,
    };
    let rows = [
        row("taxi", "phong", None, None),
        row(
            "taxi",
            "adaptive",
            Some([0.65, 0.13, 0.22]),
            Some([0.0, 0.0, 1.0]),
        ),
        row(
            "torus",
            "adaptive",
            Some([0.14, 0.14, 0.72]),
            Some([0.1, 0.1, 0.8]),
        ),
        row(
            "fine",
            "adaptive",
            Some([0.0, 0.0, 1.0]),
            Some([0.0, 0.0, 1.0]),
        ),
    ];
    let table = super::report::adaptive_section(&rows);
    let line = |case: &str| {
        table
            .lines()
            .find(|l| l.starts_with(&format!("| {case} |")))
            .unwrap_or_else(|| panic!("no row for {case} in\n{table}"))
            .to_owned()
    };
    assert!(
        line("taxi").contains("65 / 13 / 22 %; 0 / 0 / 100 % †"),
        "{table}"
    );
    assert!(
        line("torus").contains("14 / 14 / 72 %; 10 / 10 / 80 % |"),
        "{table}"
    );
    assert!(!line("fine").contains('†'), "{table}");
    assert!(table.contains("per pixel while the accuracy render split or deferred it: taxi."));
}

#[test]
fn slopes_and_thresholds_are_exact_on_power_laws() {
    // error = 100 / triangles: slope −1, 1 code at 100 triangles.
    let points: Vec<(f64, f64)> = [10.0, 50.0, 250.0, 1250.0, 6250.0]
        .into_iter()
        .map(|t| (t, 100.0 / t))
        .collect();
    let slope = log_log_slope(&points).expect("enough points");
    assert!((slope + 1.0).abs() < 1e-12, "{slope}");
    let t = triangles_to_reach(&points, 1.0).expect("reached");
    assert!((t - 100.0).abs() < 1e-9, "{t}");
    assert_eq!(triangles_to_reach(&points, 1e-6), None);
    assert_eq!(triangles_to_reach(&points, 50.0), Some(10.0));
    assert_eq!(log_log_slope(&points[..1]), None);
    assert_eq!(asymptotic(&points).len(), 2);
    // A wrong interpolation (linear instead of log–log) would miss.
    let linear_guess = 50.0 + (250.0 - 50.0) * (2.0 - 1.0) / (2.0 - 0.4);
    assert!((linear_guess - t).abs() > 10.0);
}

#[test]
fn the_pareto_front_keeps_only_undominated_points() {
    let points = [(1.0, 10.0), (2.0, 12.0), (3.0, 5.0), (4.0, 5.0), (5.0, 1.0)];
    assert_eq!(
        plot::pareto_front(&points),
        vec![(1.0, 10.0), (3.0, 5.0), (5.0, 1.0)]
    );
}

/// The largest channel difference between adaptive at `tolerance` and
/// Phong over the pixels `case`'s mesh covers, at the chart's timing size
/// (512², one sample per pixel, sRGB), and adaptive's shares.
fn adaptive_off_phong(case: &super::sweep::Case, tolerance: f32) -> (u8, [u64; 3]) {
    use lucerna_shading::{Method, RenderOptions, render};
    let protocol = super::sweep::Protocol {
        size: 512,
        samples_per_axis: 1,
    };
    let scene = case.scene();
    let options = RenderOptions {
        tolerance_codes: tolerance,
        ..super::sweep::render_options(protocol)
    };
    let phong = render(
        &scene,
        &RenderOptions {
            method: Method::Phong,
            ..options
        },
    );
    let adaptive = render(
        &scene,
        &RenderOptions {
            method: Method::Adaptive,
            ..options
        },
    );
    let covered = case.raster_coverage(protocol);
    let worst = phong
        .pixels
        .iter()
        .zip(&adaptive.pixels)
        .zip(&covered)
        .filter(|&(_, &c)| c)
        .map(|((p, a), _)| (0..3).map(|c| p[c].abs_diff(a[c])).max().unwrap_or(0))
        .max()
        .unwrap_or(0);
    (worst, adaptive.adaptive_counts.unwrap_or([0; 3]))
}

/// The guarantee on the chart's own scenes, coarse to the finest
/// (where the vertex rule decides most triangles): at tolerance 1 every
/// covered pixel is within 1 code of Phong.
#[test]
fn adaptive_stays_within_one_code_of_phong_across_the_sweep() {
    use super::sweep::Case;
    let root = workspace_root();
    let cases = [
        Case::lat_long(8),
        Case::lat_long(32),
        Case::lat_long(96),
        Case::lat_long(192),
        Case::icosphere(5),
        Case::torus(),
        Case::teapot(&root).expect("the teapot loads"),
    ];
    for case in &cases {
        let (worst, shares) = adaptive_off_phong(case, 1.0);
        assert!(
            worst <= 1,
            "{}: {worst} codes off Phong ({shares:?})",
            case.name
        );
    }
}

/// The negative control: a tolerance large enough to make every decided
/// triangle flat puts pixels of the same scenes more than a code off Phong
/// (N = 32: most triangles are large enough to be decided; the small ones
/// below adaptive's small-triangle size are lit per pixel).
#[test]
fn an_all_flat_adaptive_is_more_than_a_code_off_phong() {
    let (worst, [flat, gouraud, phong]) =
        adaptive_off_phong(&super::sweep::Case::lat_long(32), 1e30);
    assert!(
        gouraud == 0 && phong * 4 < flat,
        "{flat} flat, {gouraud} Gouraud, {phong} Phong"
    );
    assert!(worst > 1, "{worst}");
}

/// Mean FLIP between two truth images, both encoded to 8-bit sRGB.
fn truth_mean_flip(a: &lucerna_trace::TraceImage, b: &lucerna_trace::TraceImage) -> f64 {
    let (w, h) = (a.linear.width(), a.linear.height());
    super::report::mean_flip(w, h, &truth_srgb8(a), &truth_srgb8(b))
}

#[test]
fn truth_at_16_and_64_spp_is_within_mean_flip_0_001() {
    // Issue #6's sanity check in its own metric: the analytic truth at 4 × 4
    // (16) against 8 × 8 (64) samples per pixel, all pixels, protocol size.
    use lucerna_trace::{TraceOptions, protocol};
    let tracer = protocol::analytic_sphere();
    let render = |k: u32| {
        tracer
            .render(&TraceOptions {
                width: protocol::SIZE,
                height: protocol::SIZE,
                samples_per_axis: k,
                ..TraceOptions::default()
            })
            .unwrap()
    };
    let (one, four, eight) = (render(1), render(4), render(8));
    let converged = truth_mean_flip(&four, &eight);
    println!("mean FLIP, 16 vs 64 spp: {converged:.6}");
    assert!(converged <= 0.001, "{converged}");
    // Negative control: one sample per pixel (an aliased silhouette) is not
    // within the bound, so the check can fail.
    let aliased = truth_mean_flip(&one, &eight);
    println!("mean FLIP, 1 vs 64 spp: {aliased:.6}");
    assert!(aliased > 0.001, "{aliased}");
}
