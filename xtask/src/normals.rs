//! `cargo xtask normals`: the vertex-normal protocol of accuracy.md §6(1).
//!
//! For every protocol surface (sphere, ellipsoid (1, 0.7, 0.4), torus
//! R = 1 r = 0.4, height field z = 0.3·sin 2x·cos 3y), regular and jittered,
//! N = 8 … 128 and every [`Weighting`]: the angular error
//! atan2(|n × n*|, n · n*) in degrees (f64) at interior vertices against the
//! analytic normal n*; mean, p95 and max into `target/normals.csv`. Then the
//! hard assertions (cube known answers, Max on spheres, the default
//! weighting under 3° on every jittered surface at N ≥ 64) and the speed of
//! each weighting on a 1M-triangle jittered sphere (median of 5, one thread).
//!
//! **Mesh validity precondition** (accuracy.md §6(3)3, applied to the normal
//! bound): every mesh's folded triangles (face normal against the analytic
//! normals at its corners) and non-manifold edges are counted first; the
//! interior vertices that touch one are *invalid* (their fan is not a
//! disc that the surface's tangent plane sees from one side, so no one-ring
//! normal is defined there). Every row reports the maximum over all interior
//! vertices, over the valid ones, and over the invalid ones with their count;
//! the 3° bound applies to the valid vertices. A self-check runs the same
//! bound on uniform weighting, which must fail it (else the check is broken).
//!
//! Options: `--quick` stops at N = 64 and skips nothing else.

use std::fmt::Write as _;
use std::time::Instant;

use glam::{DVec3, Vec3};
use lucerna_mesh::shapes::{Surface, grid};
use lucerna_mesh::{Mesh, NormalOptions, Weighting};

const RESOLUTIONS: [u32; 5] = [8, 16, 32, 64, 128];
/// The seed of every mesh's jitter (and the height field's diagonals).
const SEED: u64 = 0x6c75_6365_726e_6131;
/// Default weighting's bound on every jittered surface at N ≥ 64.
const DEFAULT_MAX_DEG: f64 = 3.0;
/// Max weighting's bound on sphere meshes, regular or jittered. The meshes
/// are f32: the formula is exact, but the rounding of the input positions
/// (about ε·|p| / |edge|, amplified by slivers) is not. The same sums in f64
/// from the same f32 positions give the same errors (9.7e-3° at N = 128).
const MAX_ON_SPHERE_DEG: f64 = 0.02;

struct Row {
    surface: &'static str,
    jitter: f32,
    n: u32,
    weighting: Weighting,
    /// Over every interior vertex.
    mean: f64,
    p95: f64,
    max: f64,
    /// Max over the valid interior vertices (no folded triangle, no
    /// non-manifold edge).
    valid_max: f64,
    /// Max over the invalid interior vertices (0 when there are none).
    invalid_max: f64,
    validity: Validity,
}

/// The mesh validity precondition of one mesh.
#[derive(Clone, Copy, Default)]
struct Validity {
    /// Triangles whose face normal points against the sum of the analytic
    /// normals at its corners.
    folded: usize,
    /// Edges used by more than two triangles.
    non_manifold: usize,
    /// Interior vertices that touch a folded triangle or a non-manifold edge.
    invalid_vertices: usize,
}

fn angle_deg(a: Vec3, b: Vec3) -> f64 {
    let (a, b) = (a.as_dvec3(), b.as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// Mean, p95 (nearest rank) and max of `errors`.
fn summarise(errors: &mut [f64]) -> (f64, f64, f64) {
    if errors.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    errors.sort_by(f64::total_cmp);
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let rank = ((0.95 * errors.len() as f64).ceil() as usize).clamp(1, errors.len());
    (mean, errors[rank - 1], errors[errors.len() - 1])
}

/// Minimum radius ratio (2 r_in / r_circ, 1 for equilateral) of `mesh`.
fn min_radius_ratio(mesh: &Mesh) -> f64 {
    let mut min_ratio = f64::INFINITY;
    for tri in mesh.indices() {
        let p = tri.map(|v| mesh.positions()[v as usize].as_dvec3());
        let (a, b, c) = (
            p[1].distance(p[2]),
            p[2].distance(p[0]),
            p[0].distance(p[1]),
        );
        let s = 0.5 * (a + b + c);
        let area = (s * (s - a) * (s - b) * (s - c)).max(0.0).sqrt();
        let ratio = if area > 0.0 {
            // r_in = area / s, r_circ = abc / (4 area)
            2.0 * (area / s) / (a * b * c / (4.0 * area))
        } else {
            0.0
        };
        min_ratio = min_ratio.min(ratio);
    }
    min_ratio
}

/// The mesh validity precondition: folded triangles (face normal against
/// the analytic normals at its corners), non-manifold edges (more than two
/// triangles), and which vertices touch either.
fn validity(mesh: &Mesh, exact: &[Vec3], interior: &[bool]) -> (Validity, Vec<bool>) {
    let mut invalid = vec![false; mesh.vertex_count()];
    let mut folded = 0;
    let faces = mesh.face_normals();
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(3 * mesh.triangle_count());
    for (t, tri) in mesh.indices().iter().enumerate() {
        let reference: DVec3 = tri.iter().map(|&v| exact[v as usize].as_dvec3()).sum();
        if faces[t].as_dvec3().dot(reference) < 0.0 {
            folded += 1;
            for &v in tri {
                invalid[v as usize] = true;
            }
        }
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            edges.push((a.min(b), a.max(b)));
        }
    }
    edges.sort_unstable();
    let mut non_manifold = 0;
    for run in edges.chunk_by(|a, b| a == b) {
        if run.len() > 2 {
            non_manifold += 1;
            invalid[run[0].0 as usize] = true;
            invalid[run[0].1 as usize] = true;
        }
    }
    let invalid_vertices = invalid
        .iter()
        .zip(interior)
        .filter(|&(&bad, &inside)| bad && inside)
        .count();
    (
        Validity {
            folded,
            non_manifold,
            invalid_vertices,
        },
        invalid,
    )
}

/// The protocol's bound for the default weighting: max error under 3° at the
/// valid interior vertices of every jittered surface at N ≥ 64. One message
/// per row of `weighting` that breaks it.
fn bound_failures(rows: &[Row], weighting: Weighting) -> Vec<String> {
    rows.iter()
        .filter(|r| {
            r.weighting == weighting && r.jitter > 0.0 && r.n >= 64 && r.valid_max >= DEFAULT_MAX_DEG
        })
        .map(|r| {
            format!(
                "{} has max error {:.3}° at the valid vertices of jittered {} N={} (bound {DEFAULT_MAX_DEG}°; all vertices {:.3}°)",
                r.weighting.name(),
                r.valid_max,
                r.surface,
                r.n,
                r.max
            )
        })
        .collect()
}

/// Every row of one mesh and weighting: errors at the interior vertices, all
/// and split by validity.
fn measure(
    sample: &lucerna_mesh::shapes::SampledSurface,
    invalid: &[bool],
    weighting: Weighting,
) -> (f64, f64, f64, f64, f64) {
    let normals = sample.mesh.vertex_normals(weighting);
    let mut errors = Vec::new();
    let (mut valid_max, mut invalid_max) = (0.0f64, 0.0f64);
    for v in 0..normals.len() {
        if !sample.interior[v] {
            continue;
        }
        let error = angle_deg(normals[v], sample.exact_normals[v]);
        errors.push(error);
        if invalid[v] {
            invalid_max = invalid_max.max(error);
        } else {
            valid_max = valid_max.max(error);
        }
    }
    let (mean, p95, max) = summarise(&mut errors);
    (mean, p95, max, valid_max, invalid_max)
}

/// The unit cube with one diagonal per face from its first corner (§6(1)(2)).
fn triangulated_cube() -> Mesh {
    let positions = (0..8)
        .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
        .collect();
    // Corner i = (x, y, z) bits; quads counter-clockwise from outside.
    let quads: [[u32; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let indices = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    Mesh::new(positions, indices).expect("valid cube")
}

pub(crate) fn run(args: &[String]) -> Result<(), String> {
    let mut quick = false;
    for arg in args {
        match arg.as_str() {
            "--quick" => quick = true,
            other => return Err(format!("unknown option `{other}` (expected --quick)")),
        }
    }
    let resolutions: &[u32] = if quick {
        &RESOLUTIONS[..4]
    } else {
        &RESOLUTIONS
    };
    let mut failures = Vec::new();
    let mut rows = Vec::new();

    println!("Vertex-normal angular error vs analytic normals, degrees, interior vertices");
    println!("(accuracy.md §6(1); f32 meshes, errors in f64; seed {SEED:#x})");
    println!(
        "Validity precondition (accuracy.md §6(3)3): vertices touching a folded triangle or a\n\
         non-manifold edge are invalid; `valid max` is the max over the others, `inv. max` over them.\n"
    );
    println!(
        "{:<13} {:>6} {:>4} {:>8} {:>6} {:>4} {:>5} | {:>8} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "surface",
        "jitter",
        "N",
        "min r.r.",
        "folded",
        "n.m.",
        "inv.",
        "weighting",
        "mean",
        "p95",
        "max",
        "valid max",
        "inv. max"
    );
    for surface in Surface::PROTOCOL {
        for jitter in [0.0, surface.protocol_jitter()] {
            for &n in resolutions {
                let sample = grid(surface, n, jitter, SEED);
                let min_ratio = min_radius_ratio(&sample.mesh);
                let (validity, invalid) =
                    validity(&sample.mesh, &sample.exact_normals, &sample.interior);
                for weighting in Weighting::ALL {
                    let (mean, p95, max, valid_max, invalid_max) =
                        measure(&sample, &invalid, weighting);
                    println!(
                        "{:<13} {:>6} {:>4} {:>8.1e} {:>6} {:>4} {:>5} | {:>8} {:>9.3e} {:>9.3e} {:>9.3e} {:>9.3e} {:>9.3e}",
                        surface.name(),
                        jitter,
                        n,
                        min_ratio,
                        validity.folded,
                        validity.non_manifold,
                        validity.invalid_vertices,
                        weighting.name(),
                        mean,
                        p95,
                        max,
                        valid_max,
                        invalid_max
                    );
                    if weighting == Weighting::Max
                        && surface == Surface::Sphere
                        && max > MAX_ON_SPHERE_DEG
                    {
                        failures.push(format!(
                            "Max weighting has max error {max:.3e}° on the sphere, jitter {jitter}, N={n} (bound {MAX_ON_SPHERE_DEG}°)"
                        ));
                    }
                    rows.push(Row {
                        surface: surface.name(),
                        jitter,
                        n,
                        weighting,
                        mean,
                        p95,
                        max,
                        valid_max,
                        invalid_max,
                        validity,
                    });
                }
            }
        }
    }
    failures.extend(
        bound_failures(&rows, Weighting::default())
            .into_iter()
            .map(|f| format!("default weighting {f}")),
    );
    // The bound check must be able to fail: uniform weighting breaks it.
    let negative = bound_failures(&rows, Weighting::Uniform);
    if negative.is_empty() {
        failures.push(
            "self-check: uniform weighting passes the 3° bound, so the bound check cannot fail"
                .to_string(),
        );
    } else {
        println!(
            "\nself-check: the 3° bound rejects uniform weighting ({} rows, e.g. {})",
            negative.len(),
            negative[0]
        );
    }

    print_convergence(&rows);
    check_cube(&mut failures);
    print_markdown(&rows, *resolutions.last().unwrap_or(&64));
    print_jittered_markdown(&rows, 64);
    write_csv(&rows)?;
    time_weightings();

    if failures.is_empty() {
        println!("\nall assertions hold");
        Ok(())
    } else {
        for f in &failures {
            eprintln!("FAILED: {f}");
        }
        Err(format!("{} assertion(s) failed", failures.len()))
    }
}

/// Slope of a least-squares fit of log(mean) against log(N): about -2 means
/// the error falls as h², -1 as h.
fn print_convergence(rows: &[Row]) {
    println!("\nConvergence: slope of log(mean error) against log(N)");
    let mut seen: Vec<(&str, f32, Weighting)> = Vec::new();
    for r in rows {
        if !seen.contains(&(r.surface, r.jitter, r.weighting)) {
            seen.push((r.surface, r.jitter, r.weighting));
        }
    }
    for (surface, jitter, weighting) in seen {
        let points: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| {
                r.surface == surface
                    && r.jitter == jitter
                    && r.weighting == weighting
                    && r.mean > 1e-9
            })
            .map(|r| (f64::from(r.n).ln(), r.mean.ln()))
            .collect();
        if points.len() < 2 {
            println!(
                "  {surface:<13} jitter {jitter:<4} {:<8} exact (no slope)",
                weighting.name()
            );
            continue;
        }
        let count = points.len() as f64;
        let (sx, sy) = points
            .iter()
            .fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
        let (mx, my) = (sx / count, sy / count);
        let (num, den) = points.iter().fold((0.0, 0.0), |(n, d), p| {
            (n + (p.0 - mx) * (p.1 - my), d + (p.0 - mx).powi(2))
        });
        let finest = rows
            .iter()
            .filter(|r| r.surface == surface && r.jitter == jitter && r.weighting == weighting)
            .map(|r| r.mean)
            .next_back()
            .unwrap_or(0.0);
        let note = if finest < 1e-3 {
            "  (at f32 rounding level: exact)"
        } else {
            ""
        };
        println!(
            "  {surface:<13} jitter {jitter:<4} {:<8} {:>6.2}{note}",
            weighting.name(),
            num / den
        );
    }
}

/// Known answers at the cube corners (§6(1)(4)).
fn check_cube(failures: &mut Vec<String>) {
    let cube = triangulated_cube();
    let mut valence = [0; 8];
    for t in cube.indices() {
        for &v in t {
            valence[v as usize] += 1;
        }
    }
    println!("\nTriangulated unit cube, error at the asymmetric corners (4 incident triangles)");
    for weighting in Weighting::ALL {
        let normals = cube.vertex_normals(weighting);
        let errors: Vec<f64> = (0..8)
            .filter(|&v| valence[v] == 4)
            .map(|v| angle_deg(normals[v], cube.positions()[v] - Vec3::splat(0.5)))
            .collect();
        let worst = errors.iter().copied().fold(0.0, f64::max);
        println!(
            "  {:<8} {worst:.4}° over {} corners",
            weighting.name(),
            errors.len()
        );
        let ok = match weighting {
            Weighting::Uniform | Weighting::Area => {
                errors.iter().all(|e| (e - 19.47).abs() <= 0.01)
            }
            Weighting::Angle | Weighting::Max => worst <= 1e-4,
        };
        if !ok || errors.is_empty() {
            failures.push(format!(
                "cube known answer fails for {}: {errors:?}",
                weighting.name()
            ));
        }
    }
}

/// The table for the crate docs: mean / max at the finest N.
fn print_markdown(rows: &[Row], n: u32) {
    let mut text = format!(
        "\n| surface @ N={n} | {} |\n|---|{}\n",
        Weighting::ALL.map(|w| w.name()).join(" | "),
        "---|".repeat(Weighting::ALL.len())
    );
    let mut keys: Vec<(&str, f32)> = Vec::new();
    for r in rows {
        if r.n == n && !keys.contains(&(r.surface, r.jitter)) {
            keys.push((r.surface, r.jitter));
        }
    }
    for (surface, jitter) in keys {
        let label = if jitter > 0.0 {
            format!("{surface} ±{jitter}")
        } else {
            surface.to_string()
        };
        let cells: Vec<String> = Weighting::ALL
            .iter()
            .map(|&w| {
                rows.iter()
                    .find(|r| {
                        r.n == n && r.surface == surface && r.jitter == jitter && r.weighting == w
                    })
                    .map_or_else(String::new, |r| format!("{:.2e} / {:.3}", r.mean, r.max))
            })
            .collect();
        let _ = writeln!(text, "| {label} | {} |", cells.join(" | "));
    }
    println!("{text}");
}

/// The table of the jittered surfaces at `n` for the crate docs: mean / p95 /
/// max over all interior vertices / max over the valid ones, and the
/// validity counts.
fn print_jittered_markdown(rows: &[Row], n: u32) {
    let mut text = format!(
        "\n| jittered @ N={n} (folded, invalid vertices) | {} |\n|---|{}\n",
        Weighting::ALL.map(|w| w.name()).join(" | "),
        "---|".repeat(Weighting::ALL.len())
    );
    let mut keys: Vec<&str> = Vec::new();
    for r in rows {
        if r.n == n && r.jitter > 0.0 && !keys.contains(&r.surface) {
            keys.push(r.surface);
        }
    }
    for surface in keys {
        let of = |w: Weighting| {
            rows.iter()
                .find(|r| r.n == n && r.surface == surface && r.jitter > 0.0 && r.weighting == w)
        };
        let Some(first) = of(Weighting::Max) else {
            continue;
        };
        let cells: Vec<String> = Weighting::ALL
            .iter()
            .map(|&w| {
                of(w).map_or_else(String::new, |r| {
                    format!(
                        "{} / {} / {} / **{}**",
                        short(r.mean),
                        short(r.p95),
                        short(r.max),
                        short(r.valid_max)
                    )
                })
            })
            .collect();
        let _ = writeln!(
            text,
            "| {surface} ±{} ({}, {}) | {} |",
            first.jitter,
            first.validity.folded,
            first.validity.invalid_vertices,
            cells.join(" | ")
        );
    }
    println!("{text}");
}

/// Three significant digits, in e-notation below 0.01.
fn short(value: f64) -> String {
    if value != 0.0 && value.abs() < 0.01 {
        format!("{value:.1e}")
    } else {
        format!("{value:.3}")
    }
}

fn write_csv(rows: &[Row]) -> Result<(), String> {
    // The seven columns first, then the validity precondition's.
    let mut csv = String::from(
        "surface,jitter,n,weighting,mean_deg,p95_deg,max_deg,\
         valid_max_deg,invalid_max_deg,folded_triangles,non_manifold_edges,invalid_vertices\n",
    );
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{:e},{:e},{:e},{:e},{:e},{},{},{}",
            r.surface,
            r.jitter,
            r.n,
            r.weighting.name(),
            r.mean,
            r.p95,
            r.max,
            r.valid_max,
            r.invalid_max,
            r.validity.folded,
            r.validity.non_manifold,
            r.validity.invalid_vertices
        );
    }
    let dir = crate::target_dir();
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let path = dir.join("normals.csv");
    std::fs::write(&path, csv).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

/// ns per triangle on the 1 046 528-triangle jittered sphere (N = 512),
/// median of 5 runs, one thread (the computation is sequential).
fn time_weightings() {
    // with_computed_normals uses rayon: time everything on one thread.
    match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(pool) => pool.install(time_weightings_here),
        Err(e) => println!("\nno one-thread pool ({e}): timings skipped"),
    }
}

fn time_weightings_here() {
    let sample = grid(Surface::Sphere, 512, 0.35, SEED);
    let mesh = sample.mesh;
    let triangles = mesh.triangle_count() as f64;
    println!(
        "\nSpeed on the jittered sphere N=512 ({} triangles), median of 5, one thread",
        mesh.triangle_count()
    );
    let median = |f: &mut dyn FnMut()| {
        let mut times: Vec<f64> = (0..5)
            .map(|_| {
                let start = Instant::now();
                f();
                start.elapsed().as_secs_f64()
            })
            .collect();
        times.sort_by(f64::total_cmp);
        times[2]
    };
    let seconds = median(&mut || {
        std::hint::black_box(mesh.face_normals());
    });
    println!(
        "  {:<28} {:>7.2} ms {:>6.1} ns/triangle",
        "face normals",
        seconds * 1e3,
        seconds * 1e9 / triangles
    );
    for weighting in Weighting::ALL {
        let seconds = median(&mut || {
            std::hint::black_box(mesh.vertex_normals(weighting));
        });
        println!(
            "  {:<28} {:>7.2} ms {:>6.1} ns/triangle",
            format!("vertex_normals({})", weighting.name()),
            seconds * 1e3,
            seconds * 1e9 / triangles
        );
    }
    let seconds = median(&mut || {
        std::hint::black_box(
            mesh.clone()
                .with_computed_normals(&NormalOptions::default()),
        );
    });
    println!(
        "  {:<28} {:>7.2} ms {:>6.1} ns/triangle",
        "with_computed_normals(default)",
        seconds * 1e3,
        seconds * 1e9 / triangles
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rows of one jittered protocol surface at `n` for `weighting`.
    fn jittered_row(surface: Surface, n: u32, weighting: Weighting) -> Row {
        let jitter = surface.protocol_jitter();
        let sample = grid(surface, n, jitter, SEED);
        let (counts, invalid) = validity(&sample.mesh, &sample.exact_normals, &sample.interior);
        let (mean, p95, max, valid_max, invalid_max) = measure(&sample, &invalid, weighting);
        Row {
            surface: surface.name(),
            jitter,
            n,
            weighting,
            mean,
            p95,
            max,
            valid_max,
            invalid_max,
            validity: counts,
        }
    }

    /// The 3° bound at the valid vertices holds for the default on the two
    /// surfaces whose folded fans break it over all vertices, and fails for
    /// uniform and angle weighting (the check can fail).
    #[test]
    fn the_bound_holds_for_max_at_valid_vertices_and_rejects_bad_weightings() {
        let surfaces = [Surface::PROTOCOL[1], Surface::PROTOCOL[2]];
        for surface in surfaces {
            let max = jittered_row(surface, 64, Weighting::Max);
            assert!(max.validity.folded > 0 && max.validity.invalid_vertices > 0);
            assert_eq!(max.validity.non_manifold, 0);
            // Over all vertices the folded fan breaks the bound: both are shown.
            assert!(max.max > DEFAULT_MAX_DEG, "{} {}", surface.name(), max.max);
            assert!(max.invalid_max >= max.valid_max);
            assert!(bound_failures(&[max], Weighting::Max).is_empty());
            for bad in [Weighting::Uniform, Weighting::Angle] {
                let row = jittered_row(surface, 64, bad);
                assert_eq!(bound_failures(&[row], bad).len(), 1, "{}", bad.name());
            }
        }
    }

    /// A non-manifold edge makes its vertices invalid; a clean mesh has none.
    #[test]
    fn validity_counts_non_manifold_edges() {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, Vec3::NEG_Y];
        let mesh = Mesh::new(positions, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]).unwrap();
        let exact = vec![Vec3::Z; 5];
        let (counts, invalid) = validity(&mesh, &exact, &[true; 5]);
        assert_eq!(counts.non_manifold, 1);
        assert!(invalid[0] && invalid[1]);
        let clean = grid(Surface::Sphere, 8, 0.0, SEED);
        let (counts, _) = validity(&clean.mesh, &clean.exact_normals, &clean.interior);
        assert_eq!(
            (counts.folded, counts.non_manifold, counts.invalid_vertices),
            (0, 0, 0)
        );
    }
}
