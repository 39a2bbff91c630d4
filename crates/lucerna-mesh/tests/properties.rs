//! Property tests (proptest, fixed seeds, modest case counts).

use glam::{DVec3, Mat4, Quat, Vec2, Vec3};
use lucerna_mesh::{Mesh, NormalOptions, Weighting};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x006c_7563_6572_6e61),
        failure_persistence: None,
        ..Config::default()
    }
}

fn angle_deg(a: Vec3, b: Vec3) -> f64 {
    let (a, b) = (a.as_dvec3(), b.as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

fn unit_or_zero(n: Vec3) -> bool {
    n == Vec3::ZERO || (n.length() - 1.0).abs() < 1e-5
}

/// A height-field grid of `n × n` cells over [0,1]², heights and in-plane
/// jitter from `noise`, one diagonal per cell chosen by `flips`.
fn height_field(n: usize, noise: &[f32], flips: &[bool]) -> Mesh {
    let side = n + 1;
    let mut positions = Vec::with_capacity(side * side);
    for j in 0..side {
        for i in 0..side {
            let k = j * side + i;
            let jx = noise[(3 * k) % noise.len()] * 0.25;
            let jy = noise[(3 * k + 1) % noise.len()] * 0.25;
            let h = noise[(3 * k + 2) % noise.len()] * 0.3;
            positions.push(Vec3::new(
                (i as f32 + jx) / n as f32,
                (j as f32 + jy) / n as f32,
                h / n as f32,
            ));
        }
    }
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = (j * side + i) as u32;
            let b = a + 1;
            let c = a + side as u32 + 1;
            let d = a + side as u32;
            if flips[(j * n + i) % flips.len()] {
                indices.extend([[a, b, c], [a, c, d]]);
            } else {
                indices.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    Mesh::new(positions, indices).unwrap()
}

fn height_field_strategy() -> impl Strategy<Value = Mesh> {
    (
        2usize..7,
        prop::collection::vec(-1.0f32..1.0, 16..64),
        prop::collection::vec(any::<bool>(), 1..40),
    )
        .prop_map(|(n, noise, flips)| height_field(n, &noise, &flips))
}

fn rotation_strategy() -> impl Strategy<Value = Quat> {
    (
        -1.0f32..1.0,
        -1.0f32..1.0,
        -1.0f32..1.0,
        0.0f32..std::f32::consts::TAU,
    )
        .prop_map(|(x, y, z, angle)| {
            let axis = Vec3::new(x, y, z).try_normalize().unwrap_or(Vec3::Z);
            Quat::from_axis_angle(axis, angle)
        })
}

/// A random triangle soup with many degeneracies: positions on a coarse
/// lattice (so repeats and collinear corners are common), random indices.
fn soup_strategy() -> impl Strategy<Value = Mesh> {
    prop::collection::vec((0i32..3, 0i32..3, 0i32..3), 1..10).prop_flat_map(|lattice| {
        let count = lattice.len() as u32;
        let positions: Vec<Vec3> = lattice
            .iter()
            .map(|&(x, y, z)| Vec3::new(x as f32, y as f32, z as f32))
            .collect();
        prop::collection::vec([0..count, 0..count, 0..count], 0..16)
            .prop_map(move |indices| Mesh::new(positions.clone(), indices).unwrap())
    })
}

proptest! {
    #![proptest_config(config(96))]

    #[test]
    fn vertex_normals_are_unit_or_zero_where_even_the_area_sum_vanishes(
        mesh in soup_strategy(),
        tolerance in prop_oneof![
            Just(f32::NAN), Just(-1.0f32), Just(0.0f32), Just(f32::INFINITY), Just(f32::MAX),
            1e-9f32..2.0,
        ],
    ) {
        // Welding never panics, whatever the tolerance, and never grows.
        let welded = mesh.welded(tolerance);
        prop_assert!(welded.vertex_count() <= mesh.vertex_count());
        prop_assert_eq!(welded.triangle_count(), mesh.triangle_count());
        let computed = mesh.clone().with_computed_normals(&NormalOptions {
            weld_tolerance: Some(tolerance),
            ..NormalOptions::default()
        });
        prop_assert!(computed.normals().unwrap().iter().all(|n| n.is_finite()));
        let area = mesh.vertex_normals(Weighting::Area);
        for weighting in Weighting::ALL {
            for (v, n) in mesh.vertex_normals(weighting).iter().enumerate() {
                prop_assert!(n.is_finite() && unit_or_zero(*n), "{weighting:?} {v}: {n}");
                if *n == Vec3::ZERO {
                    prop_assert_eq!(area[v], Vec3::ZERO);
                }
            }
        }
        for crease in [0.0, 45.0, 180.0] {
            let out = mesh.clone().with_computed_normals(&NormalOptions {
                crease_angle_deg: crease,
                ..NormalOptions::default()
            });
            let normals = out.normals().unwrap().to_vec();
            prop_assert!(normals.iter().all(|n| n.is_finite() && unit_or_zero(*n)));
            // The output is a valid mesh.
            let rebuilt = Mesh::new(out.positions().to_vec(), out.indices().to_vec());
            prop_assert!(rebuilt.is_ok());
            prop_assert_eq!(out.triangle_count(), mesh.triangle_count());
        }
        let d = mesh.diagnostics();
        prop_assert_eq!(d.triangles, mesh.triangle_count());
    }
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn normals_are_invariant_under_rotation_translation_and_uniform_scale(
        mesh in height_field_strategy(),
        rotation in rotation_strategy(),
        translation in prop::array::uniform3(-10.0f32..10.0),
        log_scale in -2.0f32..2.0,
    ) {
        let scale = 10f32.powf(log_scale);
        // Translation in units of the scale: f32 positions far from the
        // origin relative to the mesh size lose the digits normals need.
        let matrix = Mat4::from_scale_rotation_translation(
            Vec3::splat(scale), rotation, Vec3::from_array(translation) * scale);
        let moved = mesh.transformed(matrix);
        for weighting in Weighting::ALL {
            let before = mesh.vertex_normals(weighting);
            let after = moved.vertex_normals(weighting);
            for (b, a) in before.iter().zip(&after) {
                prop_assert!(angle_deg(rotation * *b, *a) < 2e-3, "{weighting:?}: {}", angle_deg(rotation * *b, *a));
            }
        }
        let options = NormalOptions { crease_angle_deg: 180.0, ..NormalOptions::default() };
        let before = mesh.clone().with_computed_normals(&options);
        let after = moved.with_computed_normals(&options);
        prop_assert_eq!(before.vertex_count(), after.vertex_count());
        for (b, a) in before.normals().unwrap().iter().zip(after.normals().unwrap()) {
            prop_assert!(angle_deg(rotation * *b, *a) < 2e-3);
        }
    }

    #[test]
    fn crease_zero_is_flat_and_crease_180_is_fully_smooth(mesh in height_field_strategy()) {
        let flat = mesh.clone().with_computed_normals(&NormalOptions {
            crease_angle_deg: 0.0,
            ..NormalOptions::default()
        });
        prop_assert_eq!(flat.vertex_count(), 3 * mesh.triangle_count());
        let faces = flat.face_normals();
        for (t, tri) in flat.indices().iter().enumerate() {
            for &v in tri {
                prop_assert!(angle_deg(flat.normals().unwrap()[v as usize], faces[t]) < 1e-4);
            }
        }
        for weighting in Weighting::ALL {
            let smooth = mesh.clone().with_computed_normals(&NormalOptions {
                weighting,
                crease_angle_deg: 180.0,
                weld_tolerance: None,
            });
            prop_assert_eq!(smooth.vertex_count(), mesh.vertex_count());
            prop_assert_eq!(smooth.indices(), mesh.indices());
            let expected = mesh.vertex_normals(weighting);
            for (a, b) in smooth.normals().unwrap().iter().zip(&expected) {
                prop_assert!(angle_deg(*a, *b) < 1e-4);
            }
        }
    }

    #[test]
    fn a_planar_region_is_smooth_with_its_face_normal_however_triangulated(
        noise in prop::collection::vec(-1.0f32..1.0, 16..64),
        flips in prop::collection::vec(any::<bool>(), 1..40),
        n in 2usize..7,
        rotation in rotation_strategy(),
    ) {
        let plane = height_field(n, &noise, &flips);
        let flattened: Vec<Vec3> = plane.positions().iter().map(|p| Vec3::new(p.x, p.y, 0.0)).collect();
        let plane = Mesh::new(flattened, plane.indices().to_vec()).unwrap();
        let plane = plane.transformed(Mat4::from_quat(rotation));
        let expected = rotation * Vec3::Z;
        for weighting in Weighting::ALL {
            for n in plane.vertex_normals(weighting) {
                prop_assert!(angle_deg(n, expected) < 1e-3);
            }
            let computed = plane.clone().with_computed_normals(&NormalOptions {
                weighting,
                crease_angle_deg: 10.0,
                ..NormalOptions::default()
            });
            prop_assert_eq!(computed.vertex_count(), plane.vertex_count());
            for n in computed.normals().unwrap() {
                prop_assert!(angle_deg(*n, expected) < 1e-3);
            }
        }
    }

    #[test]
    fn transform_round_trips_and_keeps_face_normals_consistent(
        mesh in height_field_strategy(),
        rotation in rotation_strategy(),
        scale in prop::array::uniform3(0.2f32..5.0),
        mirror in prop::array::uniform3(any::<bool>()),
        translation in prop::array::uniform3(-10.0f32..10.0),
    ) {
        let signs = Vec3::from_array(mirror.map(|m| if m { -1.0 } else { 1.0 }));
        let matrix = Mat4::from_scale_rotation_translation(
            Vec3::from_array(scale) * signs, rotation, Vec3::from_array(translation));
        let mesh = mesh.with_computed_normals(&NormalOptions::default());
        let moved = mesh.transformed(matrix);
        let back = moved.transformed(matrix.inverse());
        prop_assert_eq!(back.indices(), mesh.indices());
        for (a, b) in back.positions().iter().zip(mesh.positions()) {
            prop_assert!(a.distance(*b) < 1e-3);
        }
        for (a, b) in back.normals().unwrap().iter().zip(mesh.normals().unwrap()) {
            prop_assert!(angle_deg(*a, *b) < 1e-2);
        }
        // The face normals computed from the transformed (re-wound) mesh are
        // the original face normals under the inverse transpose: front stays
        // front, mirrored or not.
        let normal_matrix = glam::Mat3::from_mat4(matrix).inverse().transpose();
        let faces = moved.face_normals();
        for (t, f) in mesh.face_normals().iter().enumerate() {
            let expected = (normal_matrix * *f).normalize();
            prop_assert!(angle_deg(faces[t], expected) < 1e-2, "{}", angle_deg(faces[t], expected));
        }
    }

    #[test]
    fn welding_a_soup_recovers_the_shared_mesh(mesh in height_field_strategy()) {
        let positions: Vec<Vec3> = mesh.indices().iter()
            .flat_map(|t| t.map(|v| mesh.positions()[v as usize])).collect();
        let count = positions.len() as u32;
        let soup = Mesh::new(positions, (0..count / 3).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect()).unwrap();
        let welded = soup.welded(1e-5);
        prop_assert_eq!(welded.vertex_count(), mesh.vertex_count());
        prop_assert_eq!(welded.diagnostics().boundary_edges, mesh.diagnostics().boundary_edges);
        prop_assert_eq!(welded.welded(1e-5), welded.clone());
        // Smooth normals of the soup equal those of the shared mesh.
        let a = soup.with_computed_normals(&NormalOptions::default());
        let b = mesh.with_computed_normals(&NormalOptions::default());
        prop_assert_eq!(a.vertex_count(), b.vertex_count());
        for (p, n) in a.positions().iter().zip(a.normals().unwrap()) {
            let j = b.positions().iter().position(|q| q == p).unwrap();
            prop_assert!(angle_deg(*n, b.normals().unwrap()[j]) < 1e-4);
        }
    }

    #[test]
    fn max_is_exact_when_the_one_ring_lies_on_a_sphere(
        centre in prop::array::uniform3(-0.5f64..0.5),
        log_radius in -1.0f64..1.0,
        direction in prop::array::uniform3(-1.0f64..1.0),
        ring in prop::collection::vec((0.1f64..0.6, 0.0f64..1.0), 3..10),
    ) {
        // Centre within half a radius of the origin, ring points at least
        // 0.1 radius away: the f32 rounding of the inputs (ε·|p| / |edge|)
        // stays under the 1e-4° bound; that rounding, not the formula, is
        // the whole error.
        let radius = 10f64.powf(log_radius);
        let centre = DVec3::from_array(centre) * radius;
        let up = DVec3::from_array(direction).try_normalize().unwrap_or(DVec3::Z);
        let tangent = up.any_orthonormal_vector();
        let bitangent = up.cross(tangent);
        let vertex = centre + up * radius;
        // Ring points at increasing azimuth (each in its own sector, so the
        // fan is star-shaped), random polar angle.
        let k = ring.len();
        let mut positions = vec![vertex.as_vec3()];
        for (i, &(polar, jitter)) in ring.iter().enumerate() {
            let azimuth = (i as f64 + 0.2 + 0.6 * jitter) / k as f64 * std::f64::consts::TAU;
            let dir = up * polar.cos()
                + (tangent * azimuth.cos() + bitangent * azimuth.sin()) * polar.sin();
            positions.push((centre + dir * radius).as_vec3());
        }
        let indices = (0..k as u32).map(|i| [0, 1 + i, 1 + (i + 1) % k as u32]).collect();
        let mesh = Mesh::new(positions, indices).unwrap();
        let n = mesh.vertex_normals(Weighting::Max)[0];
        let exact = (mesh.positions()[0].as_dvec3() - centre).normalize();
        let error = n.as_dvec3().cross(exact).length().atan2(n.as_dvec3().dot(exact)).to_degrees();
        prop_assert!(error <= 1e-4, "Max error {error}°");
    }
}

#[test]
fn uniform_is_not_exact_on_a_sphere_ring() {
    // Negative companion of the Max exactness property: the same kind of
    // one-ring with uneven polar angles is visibly off for uniform weights.
    let up = DVec3::Z;
    let mut positions = vec![up.as_vec3()];
    let polar: [f64; 5] = [0.05, 0.5, 0.1, 0.4, 0.2];
    for (i, p) in polar.iter().enumerate() {
        let azimuth = i as f64 / 5.0 * std::f64::consts::TAU;
        positions.push(
            (up * p.cos() + DVec3::new(azimuth.cos(), azimuth.sin(), 0.0) * p.sin()).as_vec3(),
        );
    }
    let indices = (0..5u32).map(|i| [0, 1 + i, 1 + (i + 1) % 5]).collect();
    let mesh = Mesh::new(positions, indices).unwrap();
    let uniform = mesh.vertex_normals(Weighting::Uniform)[0];
    let max = mesh.vertex_normals(Weighting::Max)[0];
    assert!(angle_deg(uniform, Vec3::Z) > 0.5);
    assert!(angle_deg(max, Vec3::Z) < 1e-4);
}

#[test]
fn uv_attribute_is_carried_through_computed_normals() {
    let mesh = height_field(3, &[0.3, -0.2, 0.5, 0.1], &[true, false]);
    let uvs: Vec<Vec2> = mesh.positions().iter().map(|p| p.truncate()).collect();
    let mesh = mesh.with_uvs(uvs).unwrap();
    let out = mesh
        .clone()
        .with_computed_normals(&NormalOptions::default());
    assert_eq!(out.vertex_count(), mesh.vertex_count());
    for (p, uv) in out.positions().iter().zip(out.uvs().unwrap()) {
        assert_eq!(p.truncate(), *uv);
    }
}
