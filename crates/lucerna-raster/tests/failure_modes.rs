//! Where rasterization fails, measured and pinned (docs/failure-modes.md,
//! items 5, 9 and 10): affine interpolation on a receding plane, coplanar
//! and nearly coplanar faces against the depth buffer, geometry behind the
//! camera and triangles far larger than the guard band. Each test prints its
//! measured numbers (`cargo test -p lucerna-raster --test failure_modes --
//! --nocapture`) and asserts bounds that the documented behaviour meets and
//! a regression would break.

use glam::{Mat4, Vec3, Vec4};
use lucerna_raster::{
    Buffer2d, ClipDepth, ClipVertex, DepthTest, Fragment, Interpolation, RasterConfig, Rasterizer,
    Visible,
};

const SIZE: u32 = 96;

/// A camera at the origin looking along −z: OpenGL's perspective matrix
/// (glam's `perspective_rh_gl`, written out: this crate builds glam without
/// its projection helpers), square aspect.
fn projection(fov_y_degrees: f32, near: f32, far: f32) -> Mat4 {
    let f = 1.0 / (fov_y_degrees.to_radians() * 0.5).tan();
    Mat4::from_cols(
        Vec4::new(f, 0.0, 0.0, 0.0),
        Vec4::new(0.0, f, 0.0, 0.0),
        Vec4::new(0.0, 0.0, (far + near) / (near - far), -1.0),
        Vec4::new(0.0, 0.0, 2.0 * far * near / (near - far), 0.0),
    )
}

/// Reversed-Z with the far plane at infinity, depth `near / −z` in (0, 1]
/// (glam's `perspective_infinite_reverse_rh`), square aspect.
fn projection_reversed(fov_y_degrees: f32, near: f32) -> Mat4 {
    let f = 1.0 / (fov_y_degrees.to_radians() * 0.5).tan();
    Mat4::from_cols(
        Vec4::new(f, 0.0, 0.0, 0.0),
        Vec4::new(0.0, f, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 0.0, -1.0),
        Vec4::new(0.0, 0.0, near, 0.0),
    )
}

/// A right-handed look-at view matrix (glam's `look_at_rh`).
fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let f = (target - eye).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    Mat4::from_cols(
        Vec4::new(s.x, u.x, -f.x, 0.0),
        Vec4::new(s.y, u.y, -f.y, 0.0),
        Vec4::new(s.z, u.z, -f.z, 0.0),
        Vec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// The view ray through the centre of pixel (x, y) for a camera at the
/// origin looking along −z with a square image.
fn ray(x: u32, y: u32, fov_y_degrees: f32) -> Vec3 {
    let t = (fov_y_degrees.to_radians() * 0.5).tan();
    let ndc_x = (x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0;
    let ndc_y = 1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0;
    Vec3::new(ndc_x * t, ndc_y * t, -1.0)
}

fn clip(m: Mat4, points: &[Vec3]) -> Vec<Vec4> {
    points.iter().map(|p| m * p.extend(1.0)).collect()
}

// ------------------------------------------------------------- item 5

/// Floor y = −1 from z = −1 to z = −41, x in ±6: `v` runs 0 → 1 with depth.
const FLOOR: [Vec3; 4] = [
    Vec3::new(-6.0, -1.0, -1.0),
    Vec3::new(6.0, -1.0, -1.0),
    Vec3::new(6.0, -1.0, -41.0),
    Vec3::new(-6.0, -1.0, -41.0),
];

/// Max and mean |v − exact| over the covered pixels of the receding floor.
fn receding_plane_error(interpolation: Interpolation) -> (f32, f32, usize) {
    let fov = 60.0;
    let m = projection(fov, 0.1, 100.0);
    let v_of = |p: Vec3| (-p.z - 1.0) / 40.0;
    let vertices: Vec<ClipVertex<f32>> = clip(m, &FLOOR)
        .into_iter()
        .zip(FLOOR)
        .map(|(position, p)| ClipVertex {
            position,
            varying: v_of(p),
        })
        .collect();
    let rasterizer = Rasterizer::new(RasterConfig {
        interpolation,
        ..RasterConfig::default()
    });
    let mut target = Buffer2d::new(SIZE, SIZE, f32::NAN);
    let shader = |f: &Fragment<f32>| Some(f.varying);
    rasterizer.draw(
        &vertices,
        &[[0, 1, 2], [0, 2, 3]],
        &shader,
        f32::NAN,
        &mut target,
    );
    let (mut max, mut sum, mut n) = (0.0f32, 0.0f64, 0usize);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let got = target.get(x, y);
            if got.is_nan() {
                continue;
            }
            let d = ray(x, y, fov);
            let hit = d * (-1.0 / d.y);
            let err = (got - v_of(hit)).abs();
            max = max.max(err);
            sum += f64::from(err);
            n += 1;
        }
    }
    (max, (sum / n as f64) as f32, n)
}

#[test]
fn affine_interpolation_swims_on_a_receding_plane_perspective_does_not() {
    let (p_max, p_mean, n) = receding_plane_error(Interpolation::Perspective);
    let (a_max, a_mean, m) = receding_plane_error(Interpolation::NoPerspective);
    println!(
        "receding floor {SIZE}x{SIZE}, {n} px: perspective max {p_max:.2e} mean {p_mean:.2e}; \
         affine max {a_max:.3} mean {a_mean:.3} (v in 0..1)"
    );
    assert_eq!(n, m, "same coverage");
    assert!(n > 1000, "the floor covers the lower half");
    assert!(p_max < 1e-3, "perspective-correct: {p_max}");
    // The broken variant: affine interpolation is off by a large part of
    // the plane's depth range.
    assert!(a_max > 0.2 && a_mean > 0.05, "affine: {a_max} {a_mean}");
}

// ------------------------------------------------------------- item 9

/// The tall box's duplicated face in `assets/models/obj-cornell-box` (the
/// file lists this quad twice, same vertex order), seen from the scene's
/// camera (eye (0, 1, 3.6), fov 38°).
const CORNELL_FACE: [Vec3; 4] = [
    Vec3::new(0.04, 0.0, -0.09),
    Vec3::new(0.04, 1.2, -0.09),
    Vec3::new(-0.53, 1.2, 0.09),
    Vec3::new(-0.53, 0.0, 0.09),
];

fn cornell_view() -> Mat4 {
    projection(38.0, 0.1, 100.0)
        * look_at(Vec3::new(0.0, 1.0, 3.6), Vec3::new(0.0, 1.0, 0.0), Vec3::Y)
}

/// Pixels where the second copy (triangles 2 and 3) wins, and covered pixels.
fn second_copy_wins(positions: &[Vec4], triangles: &[[u32; 3]], test: DepthTest) -> (usize, usize) {
    let rasterizer = Rasterizer::new(RasterConfig {
        depth_test: test,
        ..RasterConfig::default()
    });
    let vis = rasterizer.visibility(positions, triangles, SIZE, SIZE);
    let covered: Vec<&Visible> = vis.as_slice().iter().flatten().collect();
    let second = covered.iter().filter(|v| v.triangle >= 2).count();
    (second, covered.len())
}

#[test]
fn coincident_faces_resolve_deterministically() {
    let positions = clip(cornell_view(), &CORNELL_FACE);
    // Both copies fan-triangulated the same way, as tobj does for the file.
    let same = [[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 3]];
    let (flips, covered) = second_copy_wins(&positions, &same, DepthTest::Less);
    let (flips_le, _) = second_copy_wins(&positions, &same, DepthTest::LessEqual);
    // The same quad split along the other diagonal: depths differ by rounding.
    let other = [[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]];
    let (cross, _) = second_copy_wins(&positions, &other, DepthTest::Less);
    println!(
        "Cornell tall-box face twice, {covered} px: same split, Less: {flips} px of the second copy; \
         LessEqual: {flips_le}; other diagonal, Less: {cross} px ({:.1} %)",
        100.0 * cross as f64 / covered as f64
    );
    assert!(covered > 500);
    // Identical triangles give bit-identical depths: Less keeps the first
    // copy everywhere, LessEqual the last, never a mix.
    assert_eq!(flips, 0);
    assert_eq!(flips_le, covered);
    // Different triangulations of one plane: the depths of the two
    // triangulations round alike on this face (measured: none of the second
    // copy shows); at most 1 % may ever flip.
    assert!(cross <= covered / 100, "{cross}");
}

/// The receding floor (x5 deeper: 5 to 205 units away) drawn first, then a
/// copy scaled towards the eye by `1 − relative_gap`: the same pixels, each
/// nearer by that fraction of its distance. Pixels where the first (farther)
/// copy still shows are depth-precision errors. Returns (wrong, covered).
fn floor_fight(near: f32, relative_gap: f32, reversed: bool) -> (usize, usize) {
    let low: Vec<Vec3> = FLOOR
        .iter()
        .map(|p| Vec3::new(p.x, p.y, p.z * 5.0))
        .collect();
    floor_copy_fight(&low, near, relative_gap, reversed)
}

/// `floor` (a quad) drawn first, then its copy scaled towards the eye by
/// `1 − relative_gap`; returns (pixels where the farther floor shows, covered).
fn floor_copy_fight(
    floor: &[Vec3],
    near: f32,
    relative_gap: f32,
    reversed: bool,
) -> (usize, usize) {
    let fov: f32 = 60.0;
    let far_plane = 1000.0;
    let (m, config) = if reversed {
        (
            projection_reversed(fov, near),
            RasterConfig {
                clip_depth: ClipDepth::ZeroToOne,
                depth_test: DepthTest::Greater,
                clear_depth: 0.0,
                ..RasterConfig::default()
            },
        )
    } else {
        (projection(fov, near, far_plane), RasterConfig::default())
    };
    let mut points = floor.to_vec();
    points.extend(floor.iter().map(|p| *p * (1.0 - relative_gap)));
    let positions = clip(m, &points);
    let triangles = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
    let vis = Rasterizer::new(config).visibility(&positions, &triangles, SIZE, SIZE);
    let covered: Vec<&Visible> = vis.as_slice().iter().flatten().collect();
    let wrong = covered.iter().filter(|v| v.triangle < 2).count();
    (wrong, covered.len())
}

#[test]
fn nearly_coplanar_planes_fight_at_a_large_far_near_ratio() {
    let mut rows = Vec::new();
    for gap in [1e-4f32, 1e-5] {
        let (loose, n) = floor_fight(0.01, gap, false); // far/near = 1e5
        let (mid, _) = floor_fight(0.1, gap, false); // far/near = 1e4
        let (tight, _) = floor_fight(1.0, gap, false); // far/near = 1e3
        let (reversed, _) = floor_fight(0.01, gap, true); // reversed-Z, infinite far
        println!(
            "two floors {gap:e} of their distance apart, 5..205 units, {n} px, px wrong: \
             near 0.01 (far/near 1e5): {loose}; near 0.1: {mid}; near 1: {tight}; \
             reversed-Z f32 near 0.01: {reversed}"
        );
        assert!(n > 1000);
        rows.push((loose, mid, tight, reversed));
    }
    // Measured: (24, 6, 0, 0) at 1e-4 and (0, 24, 0, 0) at 1e-5: standard
    // depth with near 0.01 loses the nearer floor on ~2 % of its pixels, a
    // tighter near plane (1) and reversed-Z lose none.
    let (loose, _, tight, _) = rows[0];
    assert!(loose > 0 && tight == 0, "{rows:?}");
    assert!(rows.iter().all(|r| r.3 == 0 && r.2 == 0), "{rows:?}");
    assert!(rows.iter().all(|r| r.0 + r.1 < 200), "{rows:?}");
}

#[test]
fn reversed_z_keeps_its_precision_on_a_floor_through_the_near_plane() {
    // The floor (x in ±18) from 1 unit behind the eye to 205 in front: both
    // triangles are clipped at the near plane and the guard band, so their
    // pieces have vertices at depth 1 (reversed-Z) thousands of pixels
    // off-screen, while the pixels' depths are near / distance, 5e-5 to
    // 6e-3. Evaluated from such a vertex, the depth's rounding error is
    // relative to 1, up to ~1e-4 of a pixel's own depth: with the plane
    // evaluated from vertex 0 (the session-3 formula) the copy 1e-5 nearer
    // lost to the floor on 834 of 4482 px, the copy 1e-4 nearer on 33.
    // Evaluated from the vertex of the smallest depth (where vertex 0's is
    // more than twice that), the error is relative to the pixels' depth and
    // the copy wins everywhere.
    let through: Vec<Vec3> = FLOOR
        .iter()
        .map(|p| Vec3::new(p.x * 3.0, p.y, if p.z > -2.0 { 1.0 } else { -205.0 }))
        .collect();
    for gap in [1e-4f32, 1e-5] {
        let (reversed, n) = floor_copy_fight(&through, 0.01, gap, true);
        let (standard, _) = floor_copy_fight(&through, 0.01, gap, false);
        println!(
            "floor through the near plane and a copy {gap:e} of its distance nearer, {n} px, \
             px wrong: reversed-Z near 0.01: {reversed}; standard near 0.01, far 1000: {standard}"
        );
        assert!(n > 4000);
        assert_eq!(reversed, 0, "gap {gap}");
    }
}

#[test]
fn sub_snap_separation_is_an_exact_tie_not_a_precision_question() {
    // A second floor lifted by 3e-5 in y (not along the view ray): its
    // vertices keep their depths and move < 1/256 px on screen, so after
    // 16.8 snapping both floors are the same screen triangles with the same
    // vertex depths, an exact tie that the first-drawn floor wins under
    // Less at every pixel, whatever the depth precision.
    let positions = |near: f32| {
        let mut points: Vec<Vec3> = FLOOR.to_vec();
        points.extend(FLOOR.iter().map(|p| *p + Vec3::new(0.0, 3e-5, 0.0)));
        clip(projection(60.0, near, 100.0), &points)
    };
    let triangles = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
    for near in [0.01, 1.0] {
        let vis = Rasterizer::new(RasterConfig::default()).visibility(
            &positions(near),
            &triangles,
            SIZE,
            SIZE,
        );
        let covered: Vec<&Visible> = vis.as_slice().iter().flatten().collect();
        let first = covered.iter().filter(|v| v.triangle < 2).count();
        assert!(covered.len() > 1000);
        assert_eq!(first, covered.len(), "near {near}");
    }
}

// ------------------------------------------------------------- item 10

/// Ray-triangle hit distance along `d` from the origin (Möller–Trumbore).
fn hit(d: Vec3, [a, b, c]: [Vec3; 3]) -> Option<f32> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let s = -a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some(t)
}

#[test]
fn geometry_behind_the_camera_is_clipped_not_mirrored() {
    let fov = 60.0;
    let near = 0.1;
    let m = projection(fov, near, 100.0);
    // One vertex well behind the eye (z > 0), two in front.
    let tri = [
        Vec3::new(-1.5, -1.0, -3.0),
        Vec3::new(1.5, -1.0, -3.0),
        Vec3::new(0.3, 0.8, 4.0),
    ];
    let positions = clip(m, &tri);
    assert!(positions[2].w < 0.0, "behind the camera");
    let vis =
        Rasterizer::new(RasterConfig::default()).visibility(&positions, &[[0, 1, 2]], SIZE, SIZE);
    let (mut mismatched, mut covered, mut bad_bary) = (0usize, 0usize, 0usize);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let d = ray(x, y, fov);
            // In front of the near plane (z < −near): what should be drawn.
            let expected = hit(d, tri).is_some_and(|t| -(d.z * t) > near);
            let got = vis.get(x, y);
            if got.is_some() != expected {
                mismatched += 1;
            }
            if let Some(v) = got {
                covered += 1;
                let b = v.barycentric;
                if !b.is_finite() || b.min_element() < -1e-4 || (b.element_sum() - 1.0).abs() > 1e-4
                {
                    bad_bary += 1;
                }
            }
        }
    }
    println!(
        "triangle through the eye plane: {covered} px drawn, {mismatched} px differ from a ray cast, \
         {bad_bary} bad barycentrics"
    );
    assert!(covered > 500);
    // Only pixel centres within rounding of an edge may differ.
    assert!(mismatched <= 4, "{mismatched}");
    assert_eq!(bad_bary, 0);
}

#[test]
fn a_triangle_far_beyond_the_guard_band_covers_the_screen_exactly() {
    // NDC ±1e6: vertices ~5e7 px away, far past the 2^15 px guard band.
    let big = 1e6;
    let positions = [
        Vec4::new(-big, -big, 0.0, 1.0),
        Vec4::new(big, -big, 0.0, 1.0),
        Vec4::new(0.0, big, 0.0, 1.0),
    ];
    let vis =
        Rasterizer::new(RasterConfig::default()).visibility(&positions, &[[0, 1, 2]], SIZE, SIZE);
    let mut worst = 0.0f32;
    let mut covered = 0;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let Some(v) = vis.get(x, y) else { continue };
            covered += 1;
            // Exact barycentrics of the pixel centre (w = 1: affine = exact).
            let px = ((x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0) as f64;
            let py = (1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0) as f64;
            let big = f64::from(big);
            let c = (py + big) / (2.0 * big);
            let b = (px + big) / (2.0 * big) - 0.5 * c;
            let a = 1.0 - b - c;
            let err = (v.barycentric - Vec3::new(a as f32, b as f32, c as f32))
                .abs()
                .max_element();
            worst = worst.max(err);
        }
    }
    println!(
        "guard-band triangle: {covered} of {} px, worst barycentric error {worst:.2e}",
        SIZE * SIZE
    );
    assert_eq!(covered, SIZE * SIZE, "no hole, no missing tile");
    assert!(worst < 1e-5, "{worst}");
}
