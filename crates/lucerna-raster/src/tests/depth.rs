//! Depth precision of set-up primitives, split by stage (docs/failure-modes.md
//! item 9): the receding floor of the z-fighting picture, per pixel, the
//! rasterizer's depth against the exact depth of the same snapped plane.

use glam::{DVec4, Mat4, Vec3, Vec4};

use crate::raster::depth_at;
use crate::setup::{
    EMITTED, FLAG_TRIANGLE_W, NO_CLIP, Prim, ProjectedVertex, SetupState, Viewport, pixel_bounds,
    project_vertex, setup_triangle,
};
use crate::types::{ClipDepth, CullMode, FrontFace};

const W: u32 = 256;
const H: u32 = 160;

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

/// OpenGL's perspective (`far = None`: reversed-Z, infinite far plane).
fn projection(fov_y_degrees: f32, aspect: f32, near: f32, far: Option<f32>) -> Mat4 {
    let f = 1.0 / (fov_y_degrees.to_radians() * 0.5).tan();
    let (z, w) = match far {
        Some(far) => (
            Vec4::new(0.0, 0.0, (far + near) / (near - far), -1.0),
            Vec4::new(0.0, 0.0, 2.0 * far * near / (near - far), 0.0),
        ),
        None => (
            Vec4::new(0.0, 0.0, 0.0, -1.0),
            Vec4::new(0.0, 0.0, near, 0.0),
        ),
    };
    Mat4::from_cols(
        Vec4::new(f / aspect, 0.0, 0.0, 0.0),
        Vec4::new(0.0, f, 0.0, 0.0),
        z,
        w,
    )
}

/// The z-fighting picture's floor: y = 0, x in ±40, z from 0.5 to −400,
/// 8 × 32 cells.
fn floor() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (nx, nz) = (8u32, 32u32);
    let mut points = Vec::new();
    for j in 0..=nz {
        for i in 0..=nx {
            let x = -40.0 + 80.0 * i as f32 / nx as f32;
            let z = 0.5 - 400.5 * j as f32 / nz as f32;
            points.push(Vec3::new(x, 0.0, z));
        }
    }
    let index = |i: u32, j: u32| j * (nx + 1) + i;
    let mut triangles = Vec::new();
    for j in 0..nz {
        for i in 0..nx {
            let (a, b) = (index(i, j), index(i + 1, j));
            let (c, d) = (index(i + 1, j + 1), index(i, j + 1));
            triangles.extend([[a, b, c], [a, c, d]]);
        }
    }
    (points, triangles)
}

/// Sorted absolute values: (median, 99th percentile, max, count over 1e-5).
fn summary(mut v: Vec<f64>) -> String {
    if v.is_empty() {
        return "-".into();
    }
    v.iter_mut().for_each(|e| *e = e.abs());
    v.sort_by(f64::total_cmp);
    let q = |q: f64| v[((v.len() - 1) as f64 * q) as usize];
    let over = v.iter().filter(|&&e| e > 1e-5).count();
    format!(
        "median {:.1e} p99 {:.1e} max {:.1e} >1e-5: {over}",
        q(0.5),
        q(0.99),
        v[v.len() - 1]
    )
}

/// Relative distance errors of one depth setup's floor pixels, per stage.
#[derive(Default)]
struct Stages {
    /// (a) plane coefficients rounded to f32 (evaluated in f64).
    coefficients: Vec<f64>,
    /// (b) the rasterizer's f32 evaluation against (a).
    evaluation: Vec<f64>,
    /// (c) rounding the exact value to f32 (the floor of any f32 buffer).
    storage: Vec<f64>,
    /// (d) the exact plane of the snapped vertices against the surface.
    snapping: Vec<f64>,
    /// The rasterizer's depth against the surface.
    total: Vec<f64>,
    /// The rasterizer's depth against the exact snapped plane, in units of
    /// the f32 spacing at the exact value ((a) + (b), in ulps).
    ulps: Vec<f64>,
}

/// Which vertex the depth plane is evaluated from.
#[derive(Clone, Copy, Debug)]
enum Reference {
    /// As set up: rotated to start from the smallest depth where vertex 0's
    /// is more than twice that.
    Production,
    /// Deliberately broken: the vertex 0 of the submitted order (the
    /// session-3 formula).
    VertexZero,
}

/// Sets up the floor and measures every covered pixel centre of every
/// primitive (clipped pieces and whole triangles apart).
fn measure(near: f32, far: Option<f32>, reference: Reference) -> [Stages; 2] {
    let eye = Vec3::new(0.0, 1.5, 0.0);
    let view = look_at(eye, Vec3::new(0.0, 0.0, -6.0), Vec3::Y);
    let (points, triangles) = floor();
    let m = projection(50.0, W as f32 / H as f32, near, far) * view;
    let positions: Vec<Vec4> = points.iter().map(|p| m * p.extend(1.0)).collect();
    let s = SetupState {
        viewport: Viewport::new(W, H).unwrap(),
        cull: CullMode::None,
        front_face: FrontFace::CounterClockwise,
        clip_depth: if far.is_some() {
            ClipDepth::NegativeOneToOne
        } else {
            ClipDepth::ZeroToOne
        },
    };
    let projected: Vec<ProjectedVertex> =
        positions.iter().map(|&p| project_vertex(p, &s)).collect();
    let mut prims: Vec<Prim> = Vec::new();
    let mut clips = Vec::new();
    EMITTED.with(|e| *e.borrow_mut() = Some(Vec::new()));
    for (t, &tri) in triangles.iter().enumerate() {
        setup_triangle(
            &s,
            t as u32,
            tri,
            &projected,
            &|i| positions[i as usize],
            &mut prims,
            &mut clips,
        );
    }
    let vertices = EMITTED.with(|e| e.borrow_mut().take()).unwrap();
    assert_eq!(vertices.len(), prims.len());
    let md = m.as_dmat4();
    let world_from_clip = md.inverse();
    let n = f64::from(near);
    let mut out: [Stages; 2] = Default::default();
    for (p, v) in prims.iter().zip(&vertices) {
        // `v`: the vertices before the rotation to the smallest depth.
        let p = &match reference {
            Reference::Production => *p,
            // The session-3 formula: the plane evaluated from the vertex 0 of
            // that order (the gradient is the same).
            Reference::VertexZero => Prim {
                x: v.map(|v| v.x),
                y: v.map(|v| v.y),
                z0: v[0].z,
                ..*p
            },
        };
        let Some([x0, y0, x1, y1]) = pixel_bounds(p, &s.viewport) else {
            continue;
        };
        let st = &mut out[usize::from(p.clip != NO_CLIP && p.flags & FLAG_TRIANGLE_W == 0)];
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (i64::from(x) * 256 + 128, i64::from(y) * 256 + 128);
                let e: [i64; 3] = [(1usize, 2usize), (2, 0), (0, 1)].map(|(a, b)| {
                    let (ax, ay) = (i64::from(v[a].x), i64::from(v[a].y));
                    let (bx, by) = (i64::from(v[b].x), i64::from(v[b].y));
                    (ay - by) * px + (bx - ax) * py + (ax * by - ay * bx)
                });
                if e.iter().any(|&e| e <= 0) {
                    continue;
                }
                let area = e.iter().sum::<i64>() as f64;
                // The exact plane through the snapped vertices.
                let exact = (0..3)
                    .map(|k| e[k] as f64 / area * f64::from(v[k].z))
                    .sum::<f64>();
                let (qx, qy) = (
                    (px - i64::from(p.x[0])) as f64 / 256.0,
                    (py - i64::from(p.y[0])) as f64 / 256.0,
                );
                let coefficients =
                    f64::from(p.z0) + f64::from(p.dzdx) * qx + f64::from(p.dzdy) * qy;
                let got = f64::from(depth_at(p, x, y));
                // The floor y = 0 through the pixel centre (f64 ray cast).
                let ndc = DVec4::new(
                    2.0 * (f64::from(x) + 0.5) / f64::from(W) - 1.0,
                    1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(H),
                    0.5,
                    1.0,
                );
                let q = world_from_clip * ndc;
                let dir = q.truncate() / q.w - eye.as_dvec3();
                let hit = eye.as_dvec3() + dir * (-f64::from(eye.y) / dir.y);
                let c = md * hit.extend(1.0);
                // Depth and w · |d depth / d w| (depth error → relative distance error).
                let (truth, sensitivity) = match far.map(f64::from) {
                    Some(f) => ((c.z / c.w) * 0.5 + 0.5, f * n / ((f - n) * c.w)),
                    None => (c.z / c.w, n / c.w),
                };
                let rel = |d: f64| d / sensitivity;
                st.coefficients.push(rel(coefficients - exact));
                st.evaluation.push(rel(got - coefficients));
                st.storage.push(rel(f64::from(exact as f32) - exact));
                st.snapping.push(rel(exact - truth));
                st.total.push(rel(got - truth));
                let ulp = f64::from((exact as f32).next_up()) - f64::from(exact as f32);
                st.ulps.push((got - exact) / ulp);
            }
        }
    }
    out
}

/// The largest |value| of a list.
fn largest(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, e| m.max(e.abs()))
}

/// Item 9's floor (400 units deep, 1.5 above it, its nearest cell through
/// the near plane) under standard and reversed depth: the rasterizer's depth
/// at every covered pixel centre against the exact plane of the same snapped
/// vertices stays within 3 ulps of the pixel's depth, whole triangles and
/// near-clipped pieces alike. The old formula (the plane evaluated from
/// vertex 0, `Reference::VertexZero`) is off by thousands of ulps on the
/// clipped pieces under reversed-Z: their near-plane vertices sit at depth 1
/// far off-screen, and an error relative to 1 is ~1e-4 of a depth of 1e-3.
/// Prints the error split by stage (`cargo test -p lucerna-raster --lib
/// depth_error -- --nocapture`), as relative distance errors.
#[test]
fn depth_error_is_relative_to_the_pixels_depth() {
    let mut old_reversed_clipped = 0.0;
    for (label, near, far) in [
        ("near 0.01, far 1000", 0.01f32, Some(1000.0f32)),
        ("near 1, far 1000", 1.0, Some(1000.0)),
        ("reversed-Z near 0.01, far inf", 0.01, None),
    ] {
        for reference in [Reference::Production, Reference::VertexZero] {
            let stages = measure(near, far, reference);
            for (kind, st) in ["whole", "clipped"].iter().zip(&stages) {
                println!(
                    "{label}, {reference:?}, {kind} primitives, {} px (relative distance error; \
                     max |depth − exact plane| {:.1} ulp):",
                    st.total.len(),
                    largest(&st.ulps)
                );
                println!("  (a) coefficients {}", summary(st.coefficients.clone()));
                println!("  (b) evaluation   {}", summary(st.evaluation.clone()));
                println!("  (c) storage      {}", summary(st.storage.clone()));
                println!("  (d) snapping     {}", summary(st.snapping.clone()));
                println!("  total            {}", summary(st.total.clone()));
                assert!(st.total.len() > 4000, "{label} {kind}");
                match reference {
                    Reference::Production => {
                        assert!(largest(&st.ulps) <= 3.0, "{label} {kind}");
                    }
                    Reference::VertexZero => {
                        if far.is_none() && *kind == "clipped" {
                            old_reversed_clipped = largest(&st.ulps);
                        }
                    }
                }
            }
        }
    }
    assert!(old_reversed_clipped > 100.0, "{old_reversed_clipped}");
}

/// A whole triangle whose vertex 0 is 10× as deep as another (reversed-Z:
/// vertex 0 at distance 1, the others at 10) is rotated by setup to start
/// from the smallest depth; its clip record maps the barycentrics back. So
/// every covered pixel's barycentrics (deferred) and interpolated varyings
/// (forward, one-hot per vertex) equal, to rounding, those of the same
/// triangle under standard depth, where it is not rotated (barycentrics
/// depend on x, y and w only, and the two projections share them). Checked
/// against a deliberately wrong expectation (the barycentrics rotated by
/// one) to show the comparison can fail.
#[test]
fn rotated_triangles_keep_their_barycentrics() {
    use crate::{Buffer2d, ClipVertex, DepthTest, Fragment, RasterConfig, Rasterizer};
    let (w, h) = (96u32, 96u32);
    let points = [
        Vec3::new(0.0, -0.3, -1.0),
        Vec3::new(-4.0, 3.0, -10.0),
        Vec3::new(4.0, 2.0, -10.0),
    ];
    // (barycentrics per pixel, varyings per pixel, whether setup rotated it)
    let draw = |far: Option<f32>| {
        let m = projection(60.0, 1.0, 0.1, far);
        let positions: Vec<Vec4> = points.iter().map(|p| m * p.extend(1.0)).collect();
        let clip_depth = if far.is_some() {
            ClipDepth::NegativeOneToOne
        } else {
            ClipDepth::ZeroToOne
        };
        let s = SetupState {
            viewport: Viewport::new(w, h).unwrap(),
            cull: CullMode::None,
            front_face: FrontFace::CounterClockwise,
            clip_depth,
        };
        let projected: Vec<ProjectedVertex> =
            positions.iter().map(|&p| project_vertex(p, &s)).collect();
        let (mut prims, mut clips) = (Vec::new(), Vec::new());
        setup_triangle(
            &s,
            0,
            [0, 1, 2],
            &projected,
            &|i| positions[i as usize],
            &mut prims,
            &mut clips,
        );
        assert_eq!(prims.len(), 1);
        let rotated = prims[0].flags & FLAG_TRIANGLE_W != 0;
        let config = match far {
            Some(_) => RasterConfig::default(),
            None => RasterConfig {
                clip_depth,
                depth_test: DepthTest::Greater,
                clear_depth: 0.0,
                ..RasterConfig::default()
            },
        };
        let rasterizer = Rasterizer::new(config);
        let vis = rasterizer.visibility(&positions, &[[0, 1, 2]], w, h);
        let vertices: Vec<ClipVertex<Vec3>> = positions
            .iter()
            .zip(Vec3::AXES)
            .map(|(&position, varying)| ClipVertex { position, varying })
            .collect();
        let mut image = Buffer2d::new(w, h, Vec3::NAN);
        let shader = |f: &Fragment<Vec3>| Some(f.varying);
        rasterizer.draw(&vertices, &[[0, 1, 2]], &shader, Vec3::NAN, &mut image);
        let bary: Vec<Option<Vec3>> = vis
            .as_slice()
            .iter()
            .map(|v| v.map(|v| v.barycentric))
            .collect();
        (bary, image.as_slice().to_vec(), rotated)
    };
    let (reversed, reversed_shaded, rotated) = draw(None);
    let (standard, _, standard_rotated) = draw(Some(100.0));
    assert!(rotated && !standard_rotated);
    let (mut covered, mut worst, mut wrong) = (0, 0.0f32, 0.0f32);
    for k in 0..reversed.len() {
        assert_eq!(reversed[k].is_some(), standard[k].is_some(), "coverage");
        let (Some(got), Some(expected)) = (reversed[k], standard[k]) else {
            continue;
        };
        covered += 1;
        worst = worst
            .max((got - expected).abs().max_element())
            .max((reversed_shaded[k] - expected).abs().max_element());
        let broken = Vec3::new(expected.y, expected.z, expected.x);
        wrong = wrong.max((got - broken).abs().max_element());
    }
    println!(
        "rotated triangle: {covered} px, largest barycentric difference from the unrotated one \
         {worst:.1e} (from a rotated expectation: {wrong:.2})"
    );
    assert!(covered > 500);
    assert!(worst < 1e-6, "{worst}");
    assert!(wrong > 0.5, "{wrong}");
}
