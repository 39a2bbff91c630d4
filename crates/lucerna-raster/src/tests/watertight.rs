//! Watertightness, counted per sample with additive coverage (accuracy.md
//! §6(3)), with the broken rules of §5.1 as negative tests.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::{DVec2, Vec4};

use super::support::{
    Rng, TestMesh, clip_from_window, coverage, icosphere, orthographic, uv_sphere,
};
use crate::raster::EdgeRule;

/// Samples violating "0 + 0 or 1 + 1 front/back facets" on a closed mesh:
/// (cracks, double hits) over 10 seeded random rotations.
fn closed_mesh_errors(mesh: &TestMesh, rule: EdgeRule) -> (u64, u64) {
    let mut rng = Rng::new(0x5eed_0001);
    let (mut cracks, mut doubles) = (0, 0);
    for _ in 0..10 {
        let clip = orthographic(mesh, rng.rotation());
        let cov = coverage(rule, 512, 512, &clip, &mesh.triangles);
        for (&f, &b) in cov.front.iter().zip(&cov.back) {
            if f > 1 || b > 1 {
                doubles += 1;
            } else if f != b {
                cracks += 1;
            }
        }
    }
    (cracks, doubles)
}

#[test]
fn closed_meshes_are_watertight() {
    let sphere = uv_sphere(128, 64);
    assert_eq!(sphere.triangles.len(), 2 * 128 * 63);
    let ico = icosphere(5);
    assert_eq!(ico.triangles.len(), 20 * 4usize.pow(5));
    for mesh in [&sphere, &ico] {
        assert_eq!(closed_mesh_errors(mesh, EdgeRule::TopLeft), (0, 0));
    }
}

#[test]
fn closed_mesh_check_detects_broken_rules() {
    let sphere = uv_sphere(128, 64);
    let (_, doubles) = closed_mesh_errors(&sphere, EdgeRule::Inclusive);
    let (cracks, _) = closed_mesh_errors(&sphere, EdgeRule::Strict);
    assert!(doubles > 0, "inclusive rule should double-hit shared edges");
    assert!(cracks > 0, "strict rule should crack shared edges");
}

/// Classifies a sample against an exact shape: `Some(true)` inside,
/// `Some(false)` outside, `None` within the margin of the boundary.
fn classify(signed_distance: f64) -> Option<bool> {
    const MARGIN: f64 = 4e-3;
    if signed_distance > MARGIN {
        Some(true)
    } else if signed_distance < -MARGIN {
        Some(false)
    } else {
        None
    }
}

/// Bad samples of a shape drawn with additive coverage: inside covered
/// other than once, or outside covered at all.
fn shape_errors(
    rule: EdgeRule,
    size: u32,
    clip: &[Vec4],
    triangles: &[[u32; 3]],
    inside: impl Fn(DVec2) -> f64,
) -> u64 {
    let cov = coverage(rule, size, size, clip, triangles);
    let mut bad = 0;
    for y in 0..size {
        for x in 0..size {
            let n = cov.total(x, y);
            match classify(inside(DVec2::new(x as f64 + 0.5, y as f64 + 0.5))) {
                Some(true) if n != 1 => bad += 1,
                Some(false) if n != 0 => bad += 1,
                _ => {}
            }
        }
    }
    bad
}

/// A fan of `m` triangles around a vertex exactly on the centre of pixel
/// (256, 256), radius 200 px: (bad samples, hits on the centre sample).
fn fan_errors(m: u32, rule: EdgeRule) -> (u64, u32) {
    let (size, radius) = (512u32, 200.0);
    let centre = DVec2::new(256.5, 256.5);
    let mut clip = vec![clip_from_window(centre.x, centre.y, size, size)];
    for k in 0..m {
        let a = TAU * k as f64 / m as f64;
        let p = centre + radius * DVec2::new(a.cos(), a.sin());
        clip.push(clip_from_window(p.x, p.y, size, size));
    }
    let triangles: Vec<[u32; 3]> = (0..m).map(|k| [0, k + 1, (k + 1) % m + 1]).collect();
    let sector = TAU / m as f64;
    let inside = |p: DVec2| {
        let d = p - centre;
        let k = (d.y.atan2(d.x).rem_euclid(TAU) / sector).floor();
        let mid = (k + 0.5) * sector;
        radius * (0.5 * sector).cos() - d.dot(DVec2::new(mid.cos(), mid.sin()))
    };
    let bad = shape_errors(rule, size, &clip, &triangles, inside);
    let cov = coverage(rule, size, size, &clip, &triangles);
    (bad, cov.total(256, 256))
}

#[test]
fn fans_around_a_pixel_centre_are_watertight() {
    for m in [64, 720, 4096] {
        assert_eq!(fan_errors(m, EdgeRule::TopLeft), (0, 1), "fan of {m}");
    }
}

#[test]
fn fan_check_detects_broken_rules() {
    for m in [64, 720] {
        let (bad, hits) = fan_errors(m, EdgeRule::Inclusive);
        assert_eq!(hits, m, "inclusive: every triangle hits the shared vertex");
        assert!(bad > 0);
        let (bad, hits) = fan_errors(m, EdgeRule::Strict);
        assert_eq!(hits, 0, "strict: nobody hits the shared vertex");
        assert!(bad > 0);
    }
}

/// Squares of side `side` px around a pixel centre near the top-right corner
/// (partly off-screen), split along a diagonal, at 15 rotations.
fn square_errors(side: f64, rule: EdgeRule) -> u64 {
    let size = 512;
    let centre = DVec2::new(470.5, 40.5);
    let mut bad = 0;
    for r in 0..15 {
        let angle = FRAC_PI_2 * r as f64 / 15.0;
        let (s, c) = angle.sin_cos();
        let rot = |u: DVec2| DVec2::new(c * u.x - s * u.y, s * u.x + c * u.y);
        let h = side / 2.0;
        let corners =
            [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| centre + rot(DVec2::new(x, y)));
        let clip: Vec<Vec4> = corners
            .iter()
            .map(|p| clip_from_window(p.x, p.y, size, size))
            .collect();
        let inside = |p: DVec2| {
            let d = p - centre;
            let u = DVec2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
            h - u.x.abs().max(u.y.abs())
        };
        bad += shape_errors(rule, size, &clip, &[[0, 1, 2], [0, 2, 3]], inside);
    }
    bad
}

#[test]
fn rotated_squares_are_watertight() {
    for side in [100.0, 180.0, 260.0, 700.0] {
        assert_eq!(
            square_errors(side, EdgeRule::TopLeft),
            0,
            "square {side} px"
        );
    }
}

#[test]
fn square_check_detects_i32_edge_functions() {
    // Full i32 evaluation with 8 sub-pixel bits overflows beyond ~181 px.
    assert_eq!(square_errors(100.0, EdgeRule::I32FullEvaluation), 0);
    assert!(square_errors(260.0, EdgeRule::I32FullEvaluation) > 1000);
    assert!(square_errors(700.0, EdgeRule::I32FullEvaluation) > 100_000);
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum GridCase {
    Basic,
    Reversed,
    Projected,
}

/// The dEQP fill-rule grid: 4×4 quads of side 0.15 NDC, 256², 15 rotations.
fn grid_errors(case: GridCase, rule: EdgeRule) -> u64 {
    let size = 256;
    let mut rng = Rng::new(0xDE9_0001);
    let mut bad = 0;
    for r in 0..15 {
        let angle = PI * r as f64 / 15.0;
        let (s, c) = angle.sin_cos();
        let side = 0.15;
        let mut clip = Vec::new();
        for j in 0..5 {
            for i in 0..5 {
                let u = DVec2::new((i as f64 - 2.0) * side, (j as f64 - 2.0) * side);
                // Centred on the centre of pixel (128, 127): a shared vertex
                // sits exactly on a sample, as do many edges at angle 0.
                let p =
                    DVec2::new(c * u.x - s * u.y, s * u.x + c * u.y) + DVec2::splat(1.0 / 256.0);
                let w = if case == GridCase::Projected {
                    rng.range(0.1, 4.0)
                } else {
                    1.0
                };
                clip.push(Vec4::new((p.x * w) as f32, (p.y * w) as f32, 0.0, w as f32));
            }
        }
        let mut triangles = Vec::new();
        for j in 0..4u32 {
            for i in 0..4u32 {
                let (a, b, cc, d) = (
                    j * 5 + i,
                    j * 5 + i + 1,
                    (j + 1) * 5 + i,
                    (j + 1) * 5 + i + 1,
                );
                match case {
                    GridCase::Reversed => triangles.extend([[a, b, cc], [b, d, cc]]),
                    _ => triangles.extend([[a, b, d], [a, d, cc]]),
                }
            }
        }
        let half = 2.0 * side * size as f64 / 2.0; // grid half-extent in px
        let centre = DVec2::new(128.5, 127.5);
        let inside = |p: DVec2| {
            let d = p - centre;
            // Window y points down: undo the NDC rotation accordingly.
            let d = DVec2::new(d.x, -d.y);
            let u = DVec2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
            half - u.x.abs().max(u.y.abs())
        };
        bad += shape_errors(rule, size, &clip, &triangles, inside);
    }
    bad
}

#[test]
fn deqp_fill_rule_grid_has_no_overdraw_or_holes() {
    for case in [GridCase::Basic, GridCase::Reversed, GridCase::Projected] {
        assert_eq!(grid_errors(case, EdgeRule::TopLeft), 0, "{case:?}");
    }
}

#[test]
fn deqp_grid_check_detects_broken_rules() {
    assert!(grid_errors(GridCase::Basic, EdgeRule::Inclusive) > 0);
    assert!(grid_errors(GridCase::Projected, EdgeRule::Strict) > 0);
}
