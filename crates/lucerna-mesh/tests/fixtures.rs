//! Unit fixtures, known answers (accuracy.md §1, §6(1)) and degenerate inputs.

use glam::{Mat4, Quat, Vec2, Vec3};
use lucerna_mesh::{Attribute, Mesh, MeshError, NormalOptions, Weighting};

/// Angle between two vectors in degrees, atan2(|a × b|, a · b) in f64.
fn angle_deg(a: Vec3, b: Vec3) -> f64 {
    let (a, b) = (a.as_dvec3(), b.as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

fn is_unit(n: Vec3) -> bool {
    (n.length() - 1.0).abs() < 1e-5
}

/// The unit cube [0,1]³ with 8 shared vertices; every face is the quad
/// (a, b, c, d), counter-clockwise from outside, split along the diagonal
/// from its first corner: (a, b, c) and (a, c, d).
///
/// ```text
///     7-------6
///    /|      /|      vertex i = (i&1, (i>>1)&1, (i>>2)&1) remapped below
///   4-------5 |
///   | 3-----|-2
///   |/      |/
///   0-------1
/// ```
fn triangulated_cube() -> Mesh {
    let positions = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(0.0, 1.0, 1.0),
    ];
    let quads = [
        [0, 3, 2, 1], // z = 0, normal -z
        [4, 5, 6, 7], // z = 1, +z
        [0, 1, 5, 4], // y = 0, -y
        [3, 7, 6, 2], // y = 1, +y
        [0, 4, 7, 3], // x = 0, -x
        [1, 2, 6, 5], // x = 1, +x
    ];
    let indices = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    Mesh::new(positions, indices).unwrap()
}

/// Outward corner directions of the cube, (±1, ±1, ±1)/√3 about the centre.
fn cube_corner_normal(p: Vec3) -> Vec3 {
    (p - Vec3::splat(0.5)).normalize()
}

/// Vertices where exactly one face's diagonal ends (four incident triangles:
/// two from that face, one from each of the other two).
fn asymmetric_corners(mesh: &Mesh) -> Vec<usize> {
    let mut valence = vec![0; mesh.vertex_count()];
    for t in mesh.indices() {
        for &v in t {
            valence[v as usize] += 1;
        }
    }
    (0..mesh.vertex_count())
        .filter(|&v| valence[v] == 4)
        .collect()
}

#[test]
fn cube_known_answer_uniform_and_area_are_19_47_degrees_off() {
    let cube = triangulated_cube();
    let corners = asymmetric_corners(&cube);
    assert!(!corners.is_empty());
    // angle between (1,1,1) and (1,1,2)
    let expected = (4.0f64 / (3.0f64.sqrt() * 6.0f64.sqrt()))
        .acos()
        .to_degrees();
    assert!((expected - 19.47).abs() < 0.01);
    for weighting in [Weighting::Uniform, Weighting::Area] {
        let normals = cube.vertex_normals(weighting);
        for &v in &corners {
            let error = angle_deg(normals[v], cube_corner_normal(cube.positions()[v]));
            assert!(
                (error - 19.47).abs() < 0.01,
                "{weighting:?} at vertex {v}: {error}°"
            );
        }
    }
}

/// The known-answer check of accuracy.md §6(1)(4): exact at every cube corner.
fn exact_at_cube_corners(weighting: Weighting) -> bool {
    let cube = triangulated_cube();
    let normals = cube.vertex_normals(weighting);
    (0..8).all(|v| angle_deg(normals[v], cube_corner_normal(cube.positions()[v])) <= 1e-4)
}

#[test]
fn cube_known_answer_angle_and_max_are_exact() {
    assert!(exact_at_cube_corners(Weighting::Angle));
    assert!(exact_at_cube_corners(Weighting::Max));
}

#[test]
fn negative_uniform_and_area_fail_the_cube_known_answer() {
    // Proves the check above can fail.
    assert!(!exact_at_cube_corners(Weighting::Uniform));
    assert!(!exact_at_cube_corners(Weighting::Area));
}

#[test]
fn default_weighting_is_max() {
    assert_eq!(Weighting::default(), Weighting::Max);
    assert_eq!(NormalOptions::default().weighting, Weighting::Max);
    assert_eq!(NormalOptions::default().crease_angle_deg, 180.0);
    assert_eq!(NormalOptions::default().weld_tolerance, Some(1e-5));
}

#[test]
fn construction_rejects_bad_input_and_names_it() {
    let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    assert_eq!(
        Mesh::new(p.clone(), vec![[0, 1, 2], [0, 3, 1]]),
        Err(MeshError::IndexOutOfRange {
            triangle: 1,
            corner: 1,
            index: 3,
            vertex_count: 3
        })
    );
    let err = Mesh::new(vec![Vec3::ZERO, Vec3::new(0.0, f32::NAN, 0.0)], vec![]).unwrap_err();
    assert!(matches!(
        err,
        MeshError::NonFinitePosition { vertex: 1, .. }
    ));
    assert!(err.to_string().contains("vertex 1"));
    let mesh = Mesh::new(p, vec![[0, 1, 2]]).unwrap();
    assert_eq!(
        mesh.clone().with_normals(vec![Vec3::Z; 2]),
        Err(MeshError::AttributeCountMismatch {
            attribute: Attribute::Normals,
            expected: 3,
            found: 2
        })
    );
    assert!(matches!(
        mesh.clone()
            .with_normals(vec![Vec3::Z, Vec3::INFINITY, Vec3::Z]),
        Err(MeshError::NonFiniteNormal { vertex: 1, .. })
    ));
    assert!(matches!(
        mesh.clone().with_uvs(vec![Vec2::ZERO; 4]),
        Err(MeshError::AttributeCountMismatch {
            attribute: Attribute::Uvs,
            expected: 3,
            found: 4
        })
    ));
    assert!(matches!(
        mesh.clone()
            .with_uvs(vec![Vec2::ZERO, Vec2::ZERO, Vec2::NAN]),
        Err(MeshError::NonFiniteUv { vertex: 2, .. })
    ));
    let msg = Mesh::new(vec![Vec3::ZERO], vec![[0, 0, 7]])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("triangle 0") && msg.contains("corner 2") && msg.contains('7'),
        "{msg}"
    );
}

#[test]
fn with_normals_normalises_and_keeps_zero() {
    let mesh = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]])
        .unwrap()
        .with_normals(vec![
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::ZERO,
            Vec3::splat(1e-30),
        ])
        .unwrap();
    let n = mesh.normals().unwrap();
    assert_eq!(n[0], Vec3::Z);
    assert_eq!(n[1], Vec3::ZERO);
    assert!(is_unit(n[2]));
    assert!(mesh.without_normals().normals().is_none());
}

#[test]
fn face_normals_follow_counter_clockwise_winding_and_zero_for_degenerate() {
    let mesh = Mesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(2.0, 0.0, 0.0)],
        // ccw, cw, collinear, repeated index
        vec![[0, 1, 2], [0, 2, 1], [0, 1, 3], [0, 0, 2]],
    )
    .unwrap();
    assert_eq!(
        mesh.face_normals(),
        vec![Vec3::Z, -Vec3::Z, Vec3::ZERO, Vec3::ZERO]
    );
    let d = mesh.diagnostics();
    assert_eq!(d.degenerate_triangles, 2);
    assert_eq!(d.triangles, 4);
    assert_eq!(d.vertices, 4);
}

#[test]
fn bounds_and_aabb() {
    let mesh = Mesh::new(
        vec![Vec3::new(-1.0, 2.0, 0.0), Vec3::new(3.0, -2.0, 1.0)],
        vec![],
    )
    .unwrap();
    let b = mesh.bounds();
    assert_eq!(b.min, Vec3::new(-1.0, -2.0, 0.0));
    assert_eq!(b.max, Vec3::new(3.0, 2.0, 1.0));
    assert_eq!(b.center(), Vec3::new(1.0, 0.0, 0.5));
    assert_eq!(b.size(), Vec3::new(4.0, 4.0, 1.0));
    let empty = Mesh::new(vec![], vec![]).unwrap();
    assert_eq!(empty.bounds().min, Vec3::ZERO);
    assert_eq!(empty.bounds().max, Vec3::ZERO);
}

#[test]
fn diagnostics_of_an_open_cube_and_a_soup() {
    let cube = triangulated_cube();
    let d = cube.diagnostics();
    assert_eq!(d.boundary_edges, 0);
    assert_eq!(d.non_manifold_edges, 0);
    assert_eq!(d.duplicate_vertices, 0);
    assert_eq!(d.unused_vertices, 0);
    assert_eq!(d.degenerate_triangles, 0);
    // Drop the top face: its 4 outer edges become boundary edges.
    let open = Mesh::new(
        cube.positions().to_vec(),
        cube.indices()
            .iter()
            .copied()
            .enumerate()
            .filter(|&(t, _)| t / 2 != 1)
            .map(|(_, t)| t)
            .collect(),
    )
    .unwrap();
    assert_eq!(open.diagnostics().boundary_edges, 4);
    // A triangle soup: every triangle has its own vertices, plus one unused.
    let soup = soup_of(&cube, true);
    let d = soup.diagnostics();
    assert_eq!(d.boundary_edges, 36);
    assert_eq!(d.duplicate_vertices, 36 - 8);
    assert_eq!(d.unused_vertices, 1);
}

#[test]
fn corner_angles_and_slivers() {
    //                ·2     [0, 1, 2]: right angle at 1 (widest corner 90°)
    //              ⟋ |      [0, 1, 3]: a cap, apex 3 at 151.9° (a sliver)
    //           ⟋    |      [0, 1, 4]: a cap, apex 4 at 149.9° (not one)
    //    0 ··· 4·3 ··· 1    [0, 1, 5]: 5 on the base, collinear (degenerate)
    //            5
    // A cap of base 2 and apex angle θ has height tan((180° − θ)/2).
    let apex = |theta: f32| ((180.0 - theta) / 2.0).to_radians().tan();
    let mesh = Mesh::new(
        vec![
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 2.0, 0.0),
            Vec3::new(0.0, apex(151.9), 0.0),
            Vec3::new(0.0, apex(149.9), 0.0),
            Vec3::new(0.5, 0.0, 0.0),
        ],
        vec![[0, 1, 2], [0, 1, 3], [0, 1, 4], [0, 1, 5]],
    )
    .unwrap();
    let angles = mesh.largest_corner_angles();
    assert!((angles[0] - 90.0).abs() < 1e-4, "{angles:?}");
    assert!((angles[1] - 151.9).abs() < 1e-3, "{angles:?}");
    assert!((angles[2] - 149.9).abs() < 1e-3, "{angles:?}");
    assert_eq!(angles[3], 180.0, "degenerate: 180, never NaN");
    let d = mesh.diagnostics();
    assert_eq!((d.sliver_triangles, d.degenerate_triangles), (1, 1));
    // Repeated corners are degenerate too, not NaN.
    let repeated = Mesh::new(vec![Vec3::ZERO, Vec3::X], vec![[0, 0, 1]]).unwrap();
    assert_eq!(repeated.largest_corner_angles(), [180.0]);
}

/// Every triangle gets its own three vertices (as glTF and OBJ often
/// deliver), optionally one extra unused vertex at the end.
fn soup_of(mesh: &Mesh, unused: bool) -> Mesh {
    let mut positions: Vec<Vec3> = mesh
        .indices()
        .iter()
        .flat_map(|t| t.map(|v| mesh.positions()[v as usize]))
        .collect();
    let count = positions.len() as u32;
    if unused {
        positions.push(Vec3::splat(9.0));
    }
    let indices = (0..count / 3)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Mesh::new(positions, indices).unwrap()
}

#[test]
fn non_manifold_edge_is_counted_and_normals_stay_finite() {
    // Three triangles on the edge 0–1 (a "book" with three pages).
    let mesh = Mesh::new(
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
            Vec3::new(0.0, -1.0, 0.0),
        ],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    )
    .unwrap();
    assert_eq!(mesh.diagnostics().non_manifold_edges, 1);
    for w in Weighting::ALL {
        assert!(mesh.vertex_normals(w).iter().all(|n| is_unit(*n)));
    }
    let computed = mesh.with_computed_normals(&NormalOptions::default());
    assert!(computed.normals().unwrap().iter().all(|n| is_unit(*n)));
    // A non-manifold edge joins nothing: every triangle keeps its own normal
    // at the edge's vertices.
    assert_eq!(computed.vertex_count(), 3 * 2 + 3);
}

#[test]
fn degenerate_inputs_give_finite_documented_fallbacks() {
    // Vertex 0's fan: a zero-area triangle and a repeated-index triangle only.
    // Vertex 4 is unused. Vertices 5..8 are a good triangle.
    let mesh = Mesh::new(
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::ONE,
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::new(1.0, 0.0, 5.0),
            Vec3::new(0.0, 1.0, 5.0),
        ],
        vec![[0, 1, 2], [0, 0, 3], [5, 6, 7]],
    )
    .unwrap();
    for w in Weighting::ALL {
        let n = mesh.vertex_normals(w);
        assert!(n.iter().all(|n| n.is_finite()));
        // All-degenerate fan and unused vertex: zero (area sum is zero too).
        assert_eq!(n[0], Vec3::ZERO);
        assert_eq!(n[4], Vec3::ZERO);
        assert_eq!(n[5], Vec3::Z);
    }
    let computed = mesh.with_computed_normals(&NormalOptions::default());
    assert!(computed.normals().unwrap().iter().all(|n| n.is_finite()));
    // The unused vertex is dropped.
    assert!(computed.positions().iter().all(|&p| p != Vec3::ONE));
}

#[test]
fn degenerate_fan_falls_back_to_the_welded_vertex_normal() {
    // A square in z = 0 plus a zero-area triangle hanging off vertex 0.
    let mesh = Mesh::new(
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::Y,
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(-2.0, -2.0, 0.0),
        ],
        vec![[0, 1, 2], [0, 2, 3], [0, 4, 5]],
    )
    .unwrap();
    let computed = mesh.with_computed_normals(&NormalOptions::default());
    let n = computed.normals().unwrap();
    let degenerate = computed.indices()[2];
    // The degenerate triangle's corner at vertex 0 gets the square's normal.
    assert_eq!(n[degenerate[0] as usize], Vec3::Z);
    assert!(n.iter().all(|n| n.is_finite()));
}

#[test]
fn extreme_scales_stay_finite() {
    for scale in [1e-30f32, 1e-20, 1e20, 1e30] {
        let mesh = triangulated_cube().transformed(Mat4::from_scale(Vec3::splat(scale)));
        for w in Weighting::ALL {
            for n in mesh.vertex_normals(w) {
                assert!(
                    n.is_finite() && (n == Vec3::ZERO || is_unit(n)),
                    "{w:?} {scale}: {n}"
                );
            }
        }
        let computed = mesh.with_computed_normals(&NormalOptions::default());
        assert!(computed.normals().unwrap().iter().all(|n| n.is_finite()));
    }
}

#[test]
fn max_is_exact_on_the_cube_at_moderate_scales() {
    for scale in [1e-6f32, 1e-3, 1e3, 1e6] {
        let cube = triangulated_cube();
        let scaled = cube.transformed(Mat4::from_scale(Vec3::splat(scale)));
        let n = scaled.vertex_normals(Weighting::Max);
        for v in 0..8 {
            let error = angle_deg(n[v], cube_corner_normal(cube.positions()[v]));
            assert!(error <= 1e-4, "scale {scale}, vertex {v}: {error}°");
        }
    }
}

#[test]
fn crease_splits_the_shared_vertex_cube_exactly_at_its_edges() {
    let cube = triangulated_cube();
    let options = |crease: f32| NormalOptions {
        crease_angle_deg: crease,
        ..NormalOptions::default()
    };
    let hard = cube.clone().with_computed_normals(&options(30.0));
    assert_eq!(hard.vertex_count(), 24);
    let faces = hard.face_normals();
    for (t, tri) in hard.indices().iter().enumerate() {
        for &v in tri {
            assert!(angle_deg(hard.normals().unwrap()[v as usize], faces[t]) < 1e-5);
        }
    }
    let smooth = cube.clone().with_computed_normals(&options(180.0));
    assert_eq!(smooth.vertex_count(), 8);
    let flat = cube.with_computed_normals(&options(0.0));
    assert_eq!(flat.vertex_count(), 36);
}

#[test]
fn crease_on_a_triangle_soup_welds_first() {
    let soup = soup_of(&triangulated_cube(), false);
    let hard = soup.clone().with_computed_normals(&NormalOptions {
        crease_angle_deg: 30.0,
        ..NormalOptions::default()
    });
    assert_eq!(hard.vertex_count(), 24);
    let smooth = soup
        .clone()
        .with_computed_normals(&NormalOptions::default());
    assert_eq!(smooth.vertex_count(), 8);
    for (p, n) in smooth.positions().iter().zip(smooth.normals().unwrap()) {
        assert!(angle_deg(*n, cube_corner_normal(*p)) < 1e-4);
    }
    // Without welding the soup has no shared edges: flat faces, nothing merged.
    let unwelded = soup.with_computed_normals(&NormalOptions {
        weld_tolerance: None,
        ..NormalOptions::default()
    });
    assert_eq!(unwelded.vertex_count(), 36);
}

#[test]
fn uv_seams_survive_welding_for_connectivity() {
    // Two coplanar triangles as a soup; the shared edge has different UVs on
    // each side at one end (a seam), the same UVs at the other.
    let positions = vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::ZERO,
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::Y,
    ];
    let uvs = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.5, 0.5), // differs from vertex 0
        Vec2::new(1.0, 1.0), // equals vertex 2
        Vec2::new(0.0, 1.0),
    ];
    let mesh = Mesh::new(positions, vec![[0, 1, 2], [3, 4, 5]])
        .unwrap()
        .with_uvs(uvs)
        .unwrap();
    let out = mesh.with_computed_normals(&NormalOptions::default());
    assert_eq!(out.vertex_count(), 5);
    assert!(out.normals().unwrap().iter().all(|&n| n == Vec3::Z));
    let uv = out.uvs().unwrap();
    let [a, _, c] = out.indices()[0];
    let [d, e, _] = out.indices()[1];
    assert_ne!(a, d);
    assert_eq!(c, e);
    assert_eq!(uv[d as usize], Vec2::new(0.5, 0.5));
}

/// Two squares that touch only at the origin, 30° apart: a bow-tie vertex.
/// They share a position but no edge.
fn bow_tie() -> Mesh {
    let tilt = Quat::from_rotation_x(30f32.to_radians());
    let positions = vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::Y,
        tilt * -Vec3::X,
        tilt * Vec3::new(-1.0, -1.0, 0.0),
        tilt * -Vec3::Y,
    ];
    Mesh::new(positions, vec![[0, 1, 2], [0, 2, 3], [0, 4, 5], [0, 5, 6]]).unwrap()
}

/// What three.js `toCreasedNormals` and Assimp do: at every corner, average
/// the normals of all faces that touch the same position and whose normal is
/// within the crease angle of this face's. Kept here as the broken variant.
fn position_bucket_normals(mesh: &Mesh, crease_deg: f32) -> Vec<[Vec3; 3]> {
    let faces = mesh.face_normals();
    let cos = crease_deg.to_radians().cos();
    mesh.indices()
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            tri.map(|v| {
                let p = mesh.positions()[v as usize];
                let mut sum = Vec3::ZERO;
                for (u, other) in mesh.indices().iter().enumerate() {
                    let touches = other.iter().any(|&w| mesh.positions()[w as usize] == p);
                    if touches && faces[u].dot(faces[t]) > cos {
                        sum += faces[u];
                    }
                }
                sum.normalize_or_zero()
            })
        })
        .collect()
}

#[test]
fn crease_uses_connectivity_not_position_buckets() {
    let mesh = bow_tie();
    let faces = mesh.face_normals();
    let out = mesh.clone().with_computed_normals(&NormalOptions {
        crease_angle_deg: 45.0,
        ..NormalOptions::default()
    });
    // No shared edge between the two squares: each keeps its own normal at
    // the shared origin, so the origin is split in two.
    let normals = out.normals().unwrap();
    for (t, tri) in out.indices().iter().enumerate() {
        for &v in tri {
            assert!(angle_deg(normals[v as usize], faces[t]) < 1e-5);
        }
    }
    assert_eq!(out.vertex_count(), 8);
    // Negative: position bucketing blends the two squares at the origin.
    let bucket = position_bucket_normals(&mesh, 45.0);
    let blended = angle_deg(bucket[0][0], faces[0]);
    assert!(blended > 10.0, "bucket error {blended}°");
}

#[test]
fn inconsistently_oriented_neighbours_are_not_smoothed_together() {
    // Two coplanar triangles sharing edge 0–2, the second one wound backwards.
    let mesh = Mesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
        vec![[0, 1, 2], [0, 3, 2]],
    )
    .unwrap();
    let out = mesh.with_computed_normals(&NormalOptions::default());
    assert_eq!(out.vertex_count(), 6);
    let n = out.normals().unwrap();
    assert!(n.iter().all(|n| is_unit(*n)));
}

#[test]
fn welded_merges_positions_but_not_attributes() {
    let soup = soup_of(&triangulated_cube(), false);
    let welded = soup.welded(1e-5);
    assert_eq!(welded.vertex_count(), 8);
    assert_eq!(welded.triangle_count(), 12);
    assert_eq!(welded.diagnostics().boundary_edges, 0);
    // Per-face normals keep the hard edges: 24 distinct (position, normal).
    let faces = soup.face_normals();
    let normals = (0..36).map(|v| faces[v / 3]).collect();
    let with_normals = soup.with_normals(normals).unwrap();
    assert_eq!(with_normals.welded(1e-5).vertex_count(), 24);
    // Nearby but not within the tolerance: nothing merges.
    let close = Mesh::new(vec![Vec3::ZERO, Vec3::new(1e-3, 0.0, 0.0), Vec3::X], vec![]).unwrap();
    assert_eq!(close.welded(1e-5).vertex_count(), 3);
    assert_eq!(close.welded(1e-2).vertex_count(), 2);
    // Zero tolerance merges exact duplicates only, -0.0 == 0.0.
    let exact = Mesh::new(vec![Vec3::ZERO, Vec3::new(-0.0, 0.0, 0.0), Vec3::X], vec![]).unwrap();
    assert_eq!(exact.welded(0.0).vertex_count(), 2);
    assert_eq!(exact.welded(f32::NAN).vertex_count(), 2);
}

#[test]
fn transformed_mirror_flips_winding_and_keeps_normals_outward() {
    let cube = triangulated_cube();
    let smooth = cube
        .clone()
        .with_computed_normals(&NormalOptions::default());
    let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    let mirrored = smooth.transformed(mirror);
    assert_eq!(mirrored.indices()[0], [0, 2, 3]);
    // Face normals of the mirrored mesh still point out of its centre.
    let centre = mirrored.bounds().center();
    for (t, n) in mirrored.face_normals().iter().enumerate() {
        let p = mirrored.positions()[mirrored.indices()[t][0] as usize];
        assert!(n.dot(p - centre) > 0.0);
    }
    for (p, n) in mirrored.positions().iter().zip(mirrored.normals().unwrap()) {
        assert!(angle_deg(*n, *p - centre) < 1e-4);
    }
    // A flattening (singular) transform still gives the flattened normals.
    let flat = smooth.transformed(Mat4::from_scale(Vec3::new(1.0, 1.0, 0.0)));
    for n in flat.normals().unwrap() {
        assert!(n.is_finite());
        assert!(angle_deg(*n, Vec3::Z) < 1e-4 || angle_deg(*n, -Vec3::Z) < 1e-4);
    }
}

mod on_protocol_surfaces {
    use super::angle_deg;
    use glam::{DVec3, Vec3};
    use lucerna_mesh::shapes::{Surface, grid};
    use lucerna_mesh::{NormalOptions, Weighting};

    /// The seed `cargo xtask normals` uses.
    const SEED: u64 = 0x6c75_6365_726e_6131;

    fn interior_errors(
        sample: &lucerna_mesh::shapes::SampledSurface,
        normals: &[Vec3],
    ) -> Vec<f64> {
        (0..normals.len())
            .filter(|&v| sample.interior[v])
            .map(|v| angle_deg(normals[v], sample.exact_normals[v]))
            .collect()
    }

    #[test]
    fn max_is_exact_on_jittered_spheres_up_to_f32_rounding() {
        // Measured worst errors: 1.1e-5° (N=8), 1.0e-4° (N=16), 5.4e-4°
        // (N=32). The same sums in f64 from the same f32 positions give the
        // same numbers: the error is the rounding of the input positions,
        // amplified by slivers, not the formula.
        for (n, bound) in [(8, 1e-4), (16, 5e-4), (32, 2e-3)] {
            let sample = grid(Surface::Sphere, n, 0.35, SEED);
            let errors = interior_errors(&sample, &sample.mesh.vertex_normals(Weighting::Max));
            let worst = errors.iter().copied().fold(0.0, f64::max);
            assert!(worst <= bound, "N={n}: {worst}°");
            // Negative: angle weighting is nowhere near exact on the same mesh.
            let angle = interior_errors(&sample, &sample.mesh.vertex_normals(Weighting::Angle));
            assert!(angle.iter().copied().fold(0.0, f64::max) > 1.0);
        }
    }

    /// Max 1999 without the fold guard, in f64.
    fn unguarded_max(mesh: &lucerna_mesh::Mesh) -> Vec<Vec3> {
        let mut sums = vec![DVec3::ZERO; mesh.vertex_count()];
        for t in mesh.indices() {
            let p = t.map(|v| mesh.positions()[v as usize].as_dvec3());
            for k in 0..3 {
                let (e1, e2) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
                sums[t[k] as usize] += e1.cross(e2) / (e1.length_squared() * e2.length_squared());
            }
        }
        sums.iter()
            .map(|s| s.normalize_or_zero().as_vec3())
            .collect()
    }

    #[test]
    fn max_fold_guard_rescues_a_folded_fan() {
        let surface = Surface::Ellipsoid {
            semi_axes: Vec3::new(1.0, 0.7, 0.4),
        };
        let sample = grid(surface, 64, 0.35, SEED);
        // Negative: the plain formula turns one folded vertex around.
        let plain = interior_errors(&sample, &unguarded_max(&sample.mesh));
        let plain_worst = plain.iter().copied().fold(0.0, f64::max);
        assert!(plain_worst > 90.0, "{plain_worst}");
        let guarded = interior_errors(&sample, &sample.mesh.vertex_normals(Weighting::Max));
        let guarded_worst = guarded.iter().copied().fold(0.0, f64::max);
        assert!(guarded_worst < 5.0, "{guarded_worst}");
        // The guard leaves unfolded fans alone: the means barely move.
        let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
        assert!((mean(&plain) - mean(&guarded)).abs() < 0.05);
        // with_computed_normals applies the same guard per group.
        let computed = sample
            .mesh
            .clone()
            .with_computed_normals(&NormalOptions::default());
        assert_eq!(computed.vertex_count(), sample.mesh.vertex_count());
        // Output vertices follow the welded input order (nothing to weld here).
        assert_eq!(computed.positions(), sample.mesh.positions());
        let errors = interior_errors(&sample, computed.normals().unwrap());
        assert!(errors.iter().all(|&e| e < 5.0));
    }
}

/// `with_computed_normals` must give the same mesh, bit for bit, for any
/// rayon thread count (its fans run sequentially today; a parallel version
/// must keep this), and every output corner keeps its position and UV.
#[test]
fn computed_normals_are_identical_for_any_thread_count() {
    use lucerna_mesh::shapes::{Surface, grid};
    // 2 + 192·95 = 18 242 vertices welded from a 109 440-vertex soup: three
    // chunks of fans, with creases and UV seams (the UV is the corner's
    // triangle parity, so most shared vertices have two UVs).
    let surface = Surface::Ellipsoid {
        semi_axes: Vec3::new(1.0, 0.7, 0.4),
    };
    let shared = grid(surface, 96, 0.35, 3).mesh;
    let positions: Vec<Vec3> = shared
        .indices()
        .iter()
        .flat_map(|t| t.map(|v| shared.positions()[v as usize]))
        .collect();
    let uvs: Vec<Vec2> = (0..positions.len())
        .map(|c| Vec2::new(((c / 3) % 2) as f32, 0.0))
        .collect();
    let count = positions.len() as u32;
    let soup = Mesh::new(
        positions,
        (0..count / 3)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect(),
    )
    .unwrap()
    .with_uvs(uvs)
    .unwrap();
    for crease_angle_deg in [30.0, 180.0] {
        let options = NormalOptions {
            crease_angle_deg,
            ..NormalOptions::default()
        };
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| soup.clone().with_computed_normals(&options))
        };
        let one = run(1);
        assert!(one.vertex_count() > shared.vertex_count() * 3 / 2);
        // Stitched right: every corner has the soup's position and UV.
        for (t, (out, input)) in one.indices().iter().zip(soup.indices()).enumerate() {
            for k in 0..3 {
                let (o, i) = (out[k] as usize, input[k] as usize);
                assert_eq!(one.positions()[o], soup.positions()[i], "triangle {t}");
                assert_eq!(
                    one.uvs().unwrap()[o],
                    soup.uvs().unwrap()[i],
                    "triangle {t}"
                );
            }
        }
        let bits = |mesh: &Mesh| {
            let n: Vec<[u32; 3]> = mesh
                .normals()
                .unwrap()
                .iter()
                .map(|n| n.to_array().map(f32::to_bits))
                .collect();
            (mesh.positions().to_vec(), mesh.indices().to_vec(), n)
        };
        for threads in [2, 3, 8] {
            assert!(bits(&run(threads)) == bits(&one), "{threads} threads");
        }
    }
}
