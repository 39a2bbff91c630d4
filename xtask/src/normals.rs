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
    mean: f64,
    p95: f64,
    max: f64,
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

/// Minimum radius ratio (2 r_in / r_circ, 1 for equilateral) and the number
/// of folded triangles (face normal against the analytic normal at its corners).
fn mesh_quality(mesh: &Mesh, exact: &[Vec3]) -> (f64, usize) {
    let mut min_ratio = f64::INFINITY;
    let mut folded = 0;
    let faces = mesh.face_normals();
    for (t, tri) in mesh.indices().iter().enumerate() {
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
        let reference: DVec3 = tri.iter().map(|&v| exact[v as usize].as_dvec3()).sum();
        if faces[t].as_dvec3().dot(reference) < 0.0 {
            folded += 1;
        }
    }
    (min_ratio, folded)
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
    println!("(accuracy.md §6(1); f32 meshes, errors in f64; seed {SEED:#x})\n");
    println!(
        "{:<13} {:>6} {:>4} {:>8} {:>8} | {:>10} {:>10} {:>10}",
        "surface", "jitter", "N", "min r.r.", "folded", "weighting", "mean", "max"
    );
    for surface in Surface::PROTOCOL {
        for jitter in [0.0, surface.protocol_jitter()] {
            for &n in resolutions {
                let sample = grid(surface, n, jitter, SEED);
                let (min_ratio, folded) = mesh_quality(&sample.mesh, &sample.exact_normals);
                for weighting in Weighting::ALL {
                    let normals = sample.mesh.vertex_normals(weighting);
                    let mut errors: Vec<f64> = normals
                        .iter()
                        .zip(&sample.exact_normals)
                        .zip(&sample.interior)
                        .filter(|&(_, &inside)| inside)
                        .map(|((&n, &exact), _)| angle_deg(n, exact))
                        .collect();
                    let (mean, p95, max) = summarise(&mut errors);
                    println!(
                        "{:<13} {:>6} {:>4} {:>8.1e} {:>8} | {:>10} {:>10.3e} {:>10.3e}",
                        surface.name(),
                        jitter,
                        n,
                        min_ratio,
                        folded,
                        weighting.name(),
                        mean,
                        max
                    );
                    if weighting == Weighting::default()
                        && jitter > 0.0
                        && n >= 64
                        && max >= DEFAULT_MAX_DEG
                    {
                        failures.push(format!(
                            "default weighting {} has max error {max:.3}° on jittered {} N={n} (bound {DEFAULT_MAX_DEG}°)",
                            weighting.name(),
                            surface.name()
                        ));
                    }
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
                    });
                }
            }
        }
    }

    print_convergence(&rows);
    check_cube(&mut failures);
    print_markdown(&rows, *resolutions.last().unwrap_or(&64));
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

fn write_csv(rows: &[Row]) -> Result<(), String> {
    let mut csv = String::from("surface,jitter,n,weighting,mean_deg,p95_deg,max_deg\n");
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{:e},{:e},{:e}",
            r.surface,
            r.jitter,
            r.n,
            r.weighting.name(),
            r.mean,
            r.p95,
            r.max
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
