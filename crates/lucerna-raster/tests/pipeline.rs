//! Public-API tests: degenerate input, perspective correctness, near-plane
//! clipping, culling, flat interpolation, depth modes and deferred shading.

use std::sync::atomic::{AtomicU32, Ordering};

use glam::{DVec2, DVec3, DVec4, Vec2, Vec3, Vec4};
use lucerna_raster::{
    Buffer2d, ClipDepth, ClipVertex, CullMode, DepthTest, Fragment, FrontFace, Interpolation,
    ProvokingVertex, RasterConfig, Rasterizer, Visible, sequential_triangles,
};

/// Clip-space positions as vertices with no attributes.
fn without_varyings(positions: &[Vec4]) -> Vec<ClipVertex<()>> {
    positions
        .iter()
        .map(|&position| ClipVertex {
            position,
            varying: (),
        })
        .collect()
}

fn no_depth() -> RasterConfig {
    RasterConfig {
        depth_test: DepthTest::Always,
        depth_write: false,
        ..RasterConfig::default()
    }
}

fn clip_from_window(x: f64, y: f64, size: u32) -> Vec4 {
    Vec4::new(
        (2.0 * x / size as f64 - 1.0) as f32,
        (1.0 - 2.0 * y / size as f64) as f32,
        0.0,
        1.0,
    )
}

/// Fragment count per pixel (additive coverage) of one draw.
fn counts(raster: &Rasterizer, clip: &[Vec4], triangles: &[[u32; 3]], size: u32) -> Vec<u32> {
    let n = (size * size) as usize;
    let hits: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
    let vertices = without_varyings(clip);
    let shader = |f: &Fragment<()>| -> Option<u8> {
        assert!(f.depth.is_finite() && (0.0..=1.0).contains(&f.depth));
        hits[(f.y * size + f.x) as usize].fetch_add(1, Ordering::Relaxed);
        None
    };
    raster.draw(
        &vertices,
        triangles,
        &shader,
        0,
        &mut Buffer2d::new(size, size, 0u8),
    );
    hits.into_iter().map(AtomicU32::into_inner).collect()
}

#[test]
fn degenerate_triangles_cover_nothing() {
    let raster = Rasterizer::new(no_depth());
    let a = clip_from_window(10.5, 10.5, 64);
    let b = clip_from_window(50.5, 20.5, 64);
    let c = clip_from_window(30.5, 15.5, 64); // on the line a-b
    let tiny = clip_from_window(10.5 + 1.0 / 1024.0, 10.5, 64);
    let nan = Vec4::new(f32::NAN, 0.0, 0.0, 1.0);
    let inf = Vec4::new(0.0, f32::INFINITY, 0.0, 1.0);
    let zero_w = Vec4::ZERO;
    let far_corner = clip_from_window(30.5, 50.5, 64);
    // 8..11: a real triangle with every component negated (behind the eye).
    let clip = [
        a,
        b,
        c,
        tiny,
        nan,
        inf,
        zero_w,
        Vec4::new(0.0, 0.0, 0.0, -0.0),
        -a,
        -b,
        -far_corner,
    ];
    let triangles = [
        [0, 0, 0],  // one point
        [0, 1, 1],  // duplicate vertex
        [0, 1, 2],  // collinear
        [0, 3, 0],  // below the snapping grid
        [0, 1, 4],  // NaN
        [0, 5, 1],  // infinity
        [6, 6, 6],  // w = 0
        [6, 0, 1],  // w = 0 with two real vertices
        [0, 1, 99], // index out of range
        [7, 0, 1],  // the zero vector with a negative zero w
        [8, 9, 10], // behind the eye
    ];
    for t in triangles {
        let hits = counts(&raster, &clip, &[t], 64);
        assert!(
            hits.iter().all(|&h| h == 0),
            "degenerate triangle {t:?} covered samples"
        );
    }
    let stats = raster.draw(
        &clip.map(|position| ClipVertex {
            position,
            varying: (),
        }),
        &triangles,
        &|_: &Fragment<()>| Some(1u8),
        0,
        &mut Buffer2d::new(64, 64, 0u8),
    );
    assert_eq!(stats.triangles_submitted, triangles.len() as u64);
    assert_eq!(stats.fragments_shaded, 0);
}

#[test]
fn huge_triangles_cover_every_sample_exactly_once() {
    let raster = Rasterizer::new(no_depth());
    let size = 256;
    // ±32767 px (inside the guard band) and ±10^7 px (clipped against it),
    // and the same far corner with a tiny w.
    for extent in [32767.0, 1.0e7] {
        let lo = -extent;
        let hi = size as f64 + extent;
        let clip =
            [(lo, lo), (hi, lo), (hi, hi), (lo, hi)].map(|(x, y)| clip_from_window(x, y, size));
        let hits = counts(&raster, &clip, &[[0, 1, 2], [0, 2, 3]], size);
        assert!(
            hits.iter().all(|&h| h == 1),
            "extent {extent}: {:?}",
            hits.iter().filter(|&&h| h != 1).count()
        );
    }
    let mut clip = [(-1.0, -1.0), (3.0, -1.0), (-1.0, 3.0)].map(|(x, y)| Vec4::new(x, y, 0.0, 1.0));
    clip[1] *= 1e-6;
    let hits = counts(&raster, &clip, &[[0, 1, 2]], size);
    assert!(hits.iter().all(|&h| h <= 1));
    assert!(hits.iter().filter(|&&h| h == 1).count() > 1000);
}

/// A receding floor seen by a perspective camera, vertices placed exactly on
/// the 1/256 px grid so that the exact answer is known: a 3D-linear
/// attribute `a` has `a / w` and `1 / w` affine in screen space.
fn floor_error(interpolation: Interpolation) -> f64 {
    let size = 512u32;
    let proj = glam::dcamera::rh::proj::opengl::perspective(60f64.to_radians(), 1.0, 0.1, 100.0);
    let view = [
        DVec3::new(-6.0, -1.0, -1.5),
        DVec3::new(6.0, -1.0, -1.5),
        DVec3::new(0.5, -1.0, -40.0),
    ];
    let mut screen = [DVec2::ZERO; 3];
    let mut clip = [Vec4::ZERO; 3];
    let mut w = [0.0; 3];
    for i in 0..3 {
        let c = proj * view[i].extend(1.0);
        let s = DVec2::new(
            (c.x / c.w * 0.5 + 0.5) * size as f64,
            (0.5 - c.y / c.w * 0.5) * size as f64,
        );
        let s = (s * 256.0).round() / 256.0;
        screen[i] = s;
        w[i] = c.w;
        let ndc = DVec2::new(2.0 * s.x / size as f64 - 1.0, 1.0 - 2.0 * s.y / size as f64);
        clip[i] = DVec4::new(ndc.x * c.w, ndc.y * c.w, c.z, c.w).as_vec4();
    }
    // Attributes: view depth and a shifted view x (both linear on the floor).
    let attr = [0, 1, 2].map(|i| Vec2::new(-view[i].z as f32, (view[i].x + 10.0) as f32));
    let vertices: Vec<ClipVertex<Vec2>> = (0..3)
        .map(|i| ClipVertex {
            position: clip[i],
            varying: attr[i],
        })
        .collect();
    let raster = Rasterizer::new(RasterConfig {
        interpolation,
        ..RasterConfig::default()
    });
    let mut image = Buffer2d::new(size, size, None);
    let shader = |f: &Fragment<Vec2>| Some(Some(f.varying));
    let stats = raster.draw(&vertices, &[[0, 1, 2]], &shader, None, &mut image);
    assert!(stats.fragments_shaded > 10_000);
    let area = |a: DVec2, b: DVec2, c: DVec2| (b - a).perp_dot(c - a);
    let total = area(screen[0], screen[1], screen[2]);
    let mut worst = 0.0f64;
    for y in 0..size {
        for x in 0..size {
            let Some(got) = image.get(x, y) else { continue };
            let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            let l = [
                area(p, screen[1], screen[2]),
                area(screen[0], p, screen[2]),
                area(screen[0], screen[1], p),
            ]
            .map(|v| v / total);
            let inv_w: f64 = (0..3).map(|i| l[i] / w[i]).sum();
            for k in 0..2 {
                let exact = (0..3).map(|i| l[i] * attr[i][k] as f64 / w[i]).sum::<f64>() / inv_w;
                worst = worst.max(((got[k] as f64 - exact) / exact).abs());
            }
        }
    }
    worst
}

#[test]
fn perspective_interpolation_is_exact_on_a_receding_floor() {
    let err = floor_error(Interpolation::Perspective);
    assert!(err <= 1e-6, "max relative error {err}");
}

#[test]
fn affine_interpolation_fails_the_floor_test() {
    let err = floor_error(Interpolation::NoPerspective);
    assert!(
        err > 1.0,
        "affine interpolation should be far off, got {err}"
    );
}

#[test]
fn a_vertex_behind_the_eye_renders_exactly_its_visible_part() {
    let size = 256u32;
    let (near, far) = (0.5, 50.0);
    let proj = glam::dcamera::rh::proj::opengl::perspective(90f64.to_radians(), 1.0, near, far);
    let view = [
        DVec3::new(-1.0, -0.6, -3.0),
        DVec3::new(1.2, -0.5, -2.5),
        DVec3::new(0.1, 0.7, 1.0),
    ];
    let clip: Vec<Vec4> = view
        .iter()
        .map(|v| (proj * v.extend(1.0)).as_vec4())
        .collect();
    // Analytic: clip the view-space triangle at z = -near, project, test.
    let mut poly = Vec::new();
    for i in 0..3 {
        let (a, b) = (view[i], view[(i + 1) % 3]);
        let (da, db) = (-near - a.z, -near - b.z); // >= 0 inside
        if da >= 0.0 {
            poly.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            poly.push(a + (b - a) * (da / (da - db)));
        }
    }
    let screen: Vec<DVec2> = poly
        .iter()
        .map(|&v| {
            let c = proj * v.extend(1.0);
            DVec2::new(
                (c.x / c.w * 0.5 + 0.5) * size as f64,
                (0.5 - c.y / c.w * 0.5) * size as f64,
            )
        })
        .collect();
    let n = screen.len();
    let orientation = (0..n)
        .map(|i| screen[i].perp_dot(screen[(i + 1) % n]))
        .sum::<f64>()
        .signum();
    let distance = |p: DVec2| {
        (0..n)
            .map(|i| {
                let (a, b) = (screen[i], screen[(i + 1) % n]);
                orientation * (b - a).perp_dot(p - a) / (b - a).length()
            })
            .fold(f64::INFINITY, f64::min)
    };
    for config in [
        RasterConfig::default(),
        RasterConfig {
            clip_depth: ClipDepth::NegativeOneToOne,
            ..no_depth()
        },
    ] {
        let raster = Rasterizer::new(config);
        let hits = counts(&raster, &clip, &[[0, 1, 2]], size);
        let (mut expected, mut got, mut bad) = (0, 0, 0);
        for y in 0..size {
            for x in 0..size {
                let d = distance(DVec2::new(x as f64 + 0.5, y as f64 + 0.5));
                let h = hits[(y * size + x) as usize];
                if d.abs() < 4e-3 {
                    continue;
                }
                let inside = d > 0.0;
                expected += inside as u32;
                got += h;
                bad += (h != inside as u32) as u32;
            }
        }
        assert_eq!(bad, 0, "expected {expected} samples, got {got}");
        assert!(expected > 5000);
    }
    let stats = Rasterizer::new(RasterConfig::default()).draw(
        &clip
            .iter()
            .map(|&position| ClipVertex {
                position,
                varying: (),
            })
            .collect::<Vec<_>>(),
        &[[0, 1, 2]],
        &|_: &Fragment<()>| Some(1u8),
        0,
        &mut Buffer2d::new(size, size, 0u8),
    );
    assert_eq!(stats.triangles_clipped, 1);
}

/// A triangle wound counter-clockwise on screen.
fn ccw_triangle() -> [Vec4; 3] {
    [
        Vec4::new(-0.5, -0.5, 0.0, 1.0),
        Vec4::new(0.5, -0.5, 0.0, 1.0),
        Vec4::new(0.0, 0.5, 0.0, 1.0),
    ]
}

#[test]
fn culling_follows_mode_and_winding() {
    let ccw = ccw_triangle();
    let cw = [ccw[0], ccw[2], ccw[1]];
    for (front_face, cull, tri, drawn, front) in [
        (FrontFace::CounterClockwise, CullMode::None, ccw, true, true),
        (FrontFace::CounterClockwise, CullMode::None, cw, true, false),
        (FrontFace::CounterClockwise, CullMode::Back, ccw, true, true),
        (
            FrontFace::CounterClockwise,
            CullMode::Back,
            cw,
            false,
            false,
        ),
        (
            FrontFace::CounterClockwise,
            CullMode::Front,
            ccw,
            false,
            true,
        ),
        (
            FrontFace::CounterClockwise,
            CullMode::Front,
            cw,
            true,
            false,
        ),
        (FrontFace::Clockwise, CullMode::Back, ccw, false, false),
        (FrontFace::Clockwise, CullMode::Back, cw, true, true),
    ] {
        let raster = Rasterizer::new(RasterConfig {
            front_face,
            cull,
            ..RasterConfig::default()
        });
        let vertices = tri.map(|position| ClipVertex {
            position,
            varying: (),
        });
        let mut image = Buffer2d::new(32, 32, 0u8);
        let shader = |f: &Fragment<()>| Some(if f.front_facing { 1u8 } else { 2 });
        let stats = raster.draw(&vertices, &[[0, 1, 2]], &shader, 0, &mut image);
        let value = image.get(16, 16);
        assert_eq!(value != 0, drawn, "{front_face:?} {cull:?}");
        assert_eq!(stats.triangles_culled, (!drawn) as u64);
        if drawn {
            assert_eq!(value == 1, front, "{front_face:?} {cull:?}");
        }
    }
}

#[test]
fn flat_interpolation_uses_the_provoking_vertex() {
    let values = [
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::new(4.0, 5.0, 6.0),
        Vec3::new(7.0, 8.0, 9.0),
    ];
    for (provoking_vertex, expected) in [
        (ProvokingVertex::First, values[0]),
        (ProvokingVertex::Last, values[2]),
    ] {
        let config = RasterConfig {
            interpolation: Interpolation::Flat,
            provoking_vertex,
            ..RasterConfig::default()
        };
        let mut tri = ccw_triangle();
        tri[2].w = 3.0; // perspective must not matter
        tri[2] *= Vec4::new(3.0, 3.0, 3.0, 1.0);
        let vertices: Vec<_> = (0..3)
            .map(|i| ClipVertex {
                position: tri[i],
                varying: values[i],
            })
            .collect();
        let mut image = Buffer2d::new(32, 32, Vec3::ZERO);
        let stats = Rasterizer::new(config).draw(
            &vertices,
            &[[0, 1, 2]],
            &|f: &Fragment<Vec3>| Some(f.varying),
            Vec3::ZERO,
            &mut image,
        );
        assert!(stats.fragments_shaded > 50);
        let covered: Vec<Vec3> = image
            .as_slice()
            .iter()
            .copied()
            .filter(|&c| c != Vec3::ZERO)
            .collect();
        assert_eq!(covered.len() as u64, stats.fragments_shaded);
        assert!(
            covered.iter().all(|&c| c == expected),
            "{provoking_vertex:?}"
        );
    }
    // Smooth interpolation gives many different values (the test can fail).
    let vertices: Vec<_> = (0..3)
        .map(|i| ClipVertex {
            position: ccw_triangle()[i],
            varying: values[i],
        })
        .collect();
    let mut image = Buffer2d::new(32, 32, Vec3::ZERO);
    Rasterizer::new(RasterConfig::default()).draw(
        &vertices,
        &[[0, 1, 2]],
        &|f: &Fragment<Vec3>| Some(f.varying),
        Vec3::ZERO,
        &mut image,
    );
    assert!(
        image
            .as_slice()
            .iter()
            .filter(|&&c| c != Vec3::ZERO && c != values[0])
            .count()
            > 50
    );
}

/// Two full-screen quads, ids 0 (depth `first`) and 1 (depth `second`), in
/// that order; returns the id that ends up at the centre.
fn depth_winner(config: RasterConfig, first: f32, second: f32) -> u32 {
    let quad = |z: f32| {
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, y)| Vec4::new(x, y, z, 1.0))
    };
    let positions: Vec<Vec4> = quad(first).into_iter().chain(quad(second)).collect();
    let vertices = without_varyings(&positions);
    let triangles = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
    let mut image = Buffer2d::new(16, 16, u32::MAX);
    Rasterizer::new(config).draw(
        &vertices,
        &triangles,
        &|f: &Fragment<()>| Some(f.triangle / 2),
        u32::MAX,
        &mut image,
    );
    // The deferred path must agree.
    let mut deferred = Buffer2d::new(16, 16, u32::MAX);
    Rasterizer::new(config).draw_deferred(
        &positions,
        &triangles,
        &|_, _, v: &Visible| v.triangle / 2,
        u32::MAX,
        &mut deferred,
    );
    assert_eq!(image, deferred);
    image.get(8, 8)
}

#[test]
fn depth_compare_modes() {
    let base = RasterConfig::default();
    assert_eq!(depth_winner(base, 0.5, 0.2), 1);
    assert_eq!(depth_winner(base, 0.2, 0.5), 0);
    assert_eq!(
        depth_winner(base, 0.3, 0.3),
        0,
        "Less keeps the first of equal depths"
    );
    assert_eq!(
        depth_winner(
            RasterConfig {
                depth_test: DepthTest::LessEqual,
                ..base
            },
            0.3,
            0.3
        ),
        1
    );
    assert_eq!(
        depth_winner(
            RasterConfig {
                depth_test: DepthTest::Always,
                ..base
            },
            0.2,
            0.5
        ),
        1
    );
    assert_eq!(
        depth_winner(
            RasterConfig {
                depth_write: false,
                ..base
            },
            0.2,
            0.5
        ),
        1,
        "no depth writes"
    );
    // Everything behind the cleared depth is rejected.
    assert_eq!(
        depth_winner(
            RasterConfig {
                clear_depth: 0.1,
                ..base
            },
            0.2,
            0.5
        ),
        u32::MAX
    );
    // Reversed-Z: ZeroToOne, Greater, clear 0; a real reversed projection.
    let reversed = RasterConfig {
        clip_depth: ClipDepth::ZeroToOne,
        depth_test: DepthTest::Greater,
        clear_depth: 0.0,
        ..base
    };
    assert_eq!(depth_winner(reversed, 0.2, 0.5), 1);
    assert_eq!(depth_winner(reversed, 0.5, 0.2), 0);
    assert_eq!(
        depth_winner(
            RasterConfig {
                depth_test: DepthTest::GreaterEqual,
                ..reversed
            },
            0.3,
            0.3
        ),
        1
    );
    // With ZeroToOne a negative z is in front of the near plane: clipped away.
    assert_eq!(depth_winner(reversed, -0.2, -0.5), u32::MAX);
    // Infinite reversed-Z perspective: nearer surface wins with Greater.
    let proj = glam::camera::rh::proj::directx::perspective_infinite_reverse(1.0, 1.0, 0.1);
    let near = proj * Vec4::new(0.0, 0.0, -1.0, 1.0);
    let far = proj * Vec4::new(0.0, 0.0, -10.0, 1.0);
    assert!(near.z / near.w > far.z / far.w);
    assert_eq!(depth_winner(reversed, far.z / far.w, near.z / near.w), 1);
    assert_eq!(depth_winner(reversed, near.z / near.w, far.z / far.w), 0);
}

/// A seeded scene of overlapping triangles at random depths, some crossing
/// the near plane.
fn random_scene(seed: u64, count: usize) -> (Vec<Vec4>, Vec<[u32; 3]>) {
    let mut state = seed | 1;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f32 / (1u64 << 53) as f32
    };
    let proj = glam::camera::rh::proj::opengl::perspective(1.2, 1.0, 0.5, 100.0);
    let mut positions = Vec::new();
    for _ in 0..count {
        let centre = Vec3::new(
            next() * 8.0 - 4.0,
            next() * 8.0 - 4.0,
            -(next() * 10.0 + 0.2),
        );
        let size = 0.05 + next() * next() * 3.0;
        for _ in 0..3 {
            let offset = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * size;
            positions.push(proj * (centre + offset).extend(1.0));
        }
    }
    let triangles = sequential_triangles(positions.len());
    (positions, triangles)
}

#[test]
fn deferred_resolves_each_covered_pixel_once_with_the_nearest_triangle() {
    let size = 200u32;
    let (positions, triangles) = random_scene(7, 3000);
    let calls: Vec<AtomicU32> = (0..size * size).map(|_| AtomicU32::new(0)).collect();
    let resolve = |x: u32, y: u32, v: &Visible| {
        calls[(y * size + x) as usize].fetch_add(1, Ordering::Relaxed);
        assert!((v.barycentric.element_sum() - 1.0).abs() < 1e-5);
        assert!(v.barycentric.min_element() >= -1e-6);
        v.triangle
    };
    let raster = Rasterizer::new(RasterConfig::default());
    let mut deferred = Buffer2d::new(size, size, u32::MAX);
    let stats = raster.draw_deferred(&positions, &triangles, &resolve, u32::MAX, &mut deferred);
    assert!(stats.triangles_clipped > 0);
    // Forward rendering of the triangle ids is the reference.
    let vertices = without_varyings(&positions);
    let mut forward = Buffer2d::new(size, size, u32::MAX);
    let fstats = raster.draw(
        &vertices,
        &triangles,
        &|f: &Fragment<()>| Some(f.triangle),
        u32::MAX,
        &mut forward,
    );
    assert_eq!(deferred, forward);
    let covered = forward
        .as_slice()
        .iter()
        .filter(|&&t| t != u32::MAX)
        .count() as u64;
    assert!(covered > (size * size / 2) as u64);
    assert_eq!(stats.fragments_shaded, covered);
    assert!(
        fstats.fragments_shaded > covered,
        "forward shades hidden fragments too"
    );
    for (i, c) in calls.iter().enumerate() {
        let expected = (forward.as_slice()[i] != u32::MAX) as u32;
        assert_eq!(c.load(Ordering::Relaxed), expected);
    }
}

#[test]
fn visibility_barycentrics_match_forward_interpolation() {
    let size = 160u32;
    let (positions, triangles) = random_scene(11, 800);
    let attr = |i: usize| Vec3::new(i as f32 * 0.01, (i % 7) as f32, 1.0 + (i % 3) as f32);
    let vertices: Vec<_> = positions
        .iter()
        .enumerate()
        .map(|(i, &position)| ClipVertex {
            position,
            varying: attr(i),
        })
        .collect();
    let raster = Rasterizer::new(RasterConfig::default());
    let mut forward = Buffer2d::new(size, size, None);
    raster.draw(
        &vertices,
        &triangles,
        &|f: &Fragment<Vec3>| Some(Some((f.triangle, f.varying, f.depth))),
        None,
        &mut forward,
    );
    let vis = raster.visibility(&positions, &triangles, size, size);
    let mut compared = 0;
    for y in 0..size {
        for x in 0..size {
            match (vis.get(x, y), forward.get(x, y)) {
                (None, None) => {}
                (Some(v), Some((t, value, depth))) => {
                    assert_eq!(v.triangle, t);
                    assert_eq!(v.depth, depth);
                    let tri = triangles[t as usize];
                    let b = v.barycentric;
                    let from_bary = attr(tri[0] as usize) * b.x
                        + attr(tri[1] as usize) * b.y
                        + attr(tri[2] as usize) * b.z;
                    assert!(
                        (from_bary - value).abs().max_element() < 1e-4,
                        "{from_bary} vs {value}"
                    );
                    compared += 1;
                }
                other => panic!("visibility and forward disagree at ({x}, {y}): {other:?}"),
            }
        }
    }
    assert!(compared > 5000);
}

#[test]
fn draw_with_depth_continues_a_frame() {
    let size = 128u32;
    let (positions, triangles) = random_scene(3, 1000);
    let vertices = without_varyings(&positions);
    let raster = Rasterizer::new(RasterConfig::default());
    let shader = |f: &Fragment<()>| Some(f.triangle);
    let mut one_pass = Buffer2d::new(size, size, u32::MAX);
    raster.draw(&vertices, &triangles, &shader, u32::MAX, &mut one_pass);
    // Two passes over halves of the list into the same colour + depth.
    let mut two_pass = Buffer2d::new(size, size, u32::MAX);
    let mut depth = Buffer2d::new(size, size, 1.0f32);
    let (a, b) = triangles.split_at(triangles.len() / 2);
    raster.draw_with_depth(&vertices, a, &shader, &mut two_pass, &mut depth);
    let offset: Vec<[u32; 3]> = b.to_vec();
    let shader_b = |f: &Fragment<()>| Some(f.triangle + a.len() as u32);
    raster.draw_with_depth(&vertices, &offset, &shader_b, &mut two_pass, &mut depth);
    assert_eq!(one_pass, two_pass);
    // The depth-only pass produces the same depth buffer.
    let mut z_only = Buffer2d::new(size, size, 0.0f32);
    raster.draw_depth(&positions, &triangles, &mut z_only);
    assert_eq!(z_only, depth);
}
