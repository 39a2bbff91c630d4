//! Built-in meshes, and the sampled analytic surfaces the normal-accuracy
//! measurement runs on.
//!
//! Every generator returns a closed, consistently wound mesh (except
//! [`plane`], which is open): counter-clockwise seen from outside is the front,
//! so face normals point outward. No triangle is degenerate. The shapes that
//! have normals carry the *exact analytic* normal at each vertex, computed in
//! f64. Coordinates follow the renderer's convention, +y up: spheres and
//! ellipsoids have their poles on the y axis, the torus lies around the y
//! axis, the plane lies in y = 0 facing +y.
//!
//! Lat-long shapes (sphere, ellipsoid) use one shared vertex per pole and no
//! seam duplicates, so they are closed by index (every edge is shared by
//! exactly two triangles) and have `2 + slices·(stacks − 1)` vertices and
//! `2·slices·(stacks − 1)` triangles: pole fans plus quads split along the
//! same diagonal.
//!
//! Counts below the smallest meaningful mesh are raised to it (documented per
//! function). Sizes must be finite; a generator panics on a NaN or infinite
//! size, since it cannot build a valid mesh from one.
//!
//! [`grid`] samples the measurement surfaces of the accuracy protocol
//! (`accuracy.md` §1.4 and §6(1)): regular or jittered, without normals, with
//! the exact normals beside them.

use core::f64::consts::{PI, TAU};
use std::collections::HashMap;

use glam::{DVec3, Vec3};

use crate::Mesh;

/// The highest [`icosphere`] level built (20·4¹⁰ ≈ 21 million triangles);
/// higher levels are clamped to it.
pub const MAX_ICOSPHERE_LEVEL: u32 = 10;

/// Validates generated data into a [`Mesh`]. Generated indices are always in
/// range, so the only possible failure is a non-finite size.
fn build(positions: Vec<Vec3>, indices: Vec<[u32; 3]>, normals: Option<Vec<Vec3>>) -> Mesh {
    let mesh = Mesh::new(positions, indices)
        .expect("shape sizes must be finite (generated indices are always in range)");
    match normals {
        Some(normals) => mesh
            .with_normals(normals)
            .expect("shape sizes must be finite"),
        None => mesh,
    }
}

/// Index of a vertex in the lat-long layout: vertex 0 is the north pole
/// (+y), then `stacks − 1` rings of `slices` vertices from north to south,
/// then the south pole.
fn lat_long_indices(slices: u32, stacks: u32) -> Vec<[u32; 3]> {
    let ring = |i: u32, j: u32| 1 + (i - 1) * slices + j % slices;
    let south = 1 + (stacks - 1) * slices;
    let mut indices = Vec::with_capacity(2 * slices as usize * (stacks as usize - 1));
    for j in 0..slices {
        indices.push([0, ring(1, j + 1), ring(1, j)]);
    }
    for i in 1..stacks - 1 {
        for j in 0..slices {
            let (a, b) = (ring(i, j), ring(i, j + 1));
            let (c, d) = (ring(i + 1, j + 1), ring(i + 1, j));
            indices.push([a, b, c]);
            indices.push([a, c, d]);
        }
    }
    for j in 0..slices {
        indices.push([ring(stacks - 1, j), ring(stacks - 1, j + 1), south]);
    }
    indices
}

/// The parameter points (polar angle θ from +y, azimuth φ) of the lat-long
/// layout, optionally jittered by up to `jitter` cells (poles stay put).
fn lat_long_parameters(
    slices: u32,
    stacks: u32,
    jitter: f64,
    rng: &mut XorShift64Star,
) -> Vec<(f64, f64)> {
    let d_theta = PI / f64::from(stacks);
    let d_phi = TAU / f64::from(slices);
    let mut parameters = Vec::with_capacity(2 + (slices * (stacks - 1)) as usize);
    parameters.push((0.0, 0.0));
    for i in 1..stacks {
        for j in 0..slices {
            let (u, v) = (rng.symmetric(), rng.symmetric());
            parameters.push((
                (f64::from(i) + jitter * u) * d_theta,
                (f64::from(j) + jitter * v) * d_phi,
            ));
        }
    }
    parameters.push((PI, 0.0));
    parameters
}

/// The unit-sphere point at polar angle θ (from +y) and azimuth φ.
fn unit_sphere(theta: f64, phi: f64) -> DVec3 {
    let (sin_theta, cos_theta) = theta.sin_cos();
    let (sin_phi, cos_phi) = phi.sin_cos();
    DVec3::new(sin_theta * cos_phi, cos_theta, sin_theta * sin_phi)
}

/// The outward normal of the ellipsoid with `semi_axes` at the point
/// `semi_axes · unit`: `(x/a, y/b, z/c)`, written as `(x·bc, y·ac, z·ab)` so
/// a zero semi-axis gives no division by zero.
fn ellipsoid_normal(semi_axes: DVec3, unit: DVec3) -> DVec3 {
    let (a, b, c) = (semi_axes.x, semi_axes.y, semi_axes.z);
    (unit * DVec3::new(b * c, a * c, a * b)).normalize_or_zero()
}

fn to_f32(v: DVec3) -> Vec3 {
    v.as_vec3()
}

/// A lat-long sphere: `slices` around the y axis (at least 3), `stacks` from
/// pole to pole (at least 2), `2·slices·(stacks − 1)` triangles (24 × 12 gives
/// 528), exact normals.
#[must_use]
pub fn uv_sphere(radius: f32, slices: u32, stacks: u32) -> Mesh {
    ellipsoid(Vec3::splat(radius), slices, stacks)
}

/// A lat-long ellipsoid with semi-axes `semi_axes` along x, y, z (poles on
/// y): `slices` at least 3, `stacks` at least 2, `2·slices·(stacks − 1)`
/// triangles, exact normals `∝ (x/a², y/b², z/c²)`.
#[must_use]
pub fn ellipsoid(semi_axes: Vec3, slices: u32, stacks: u32) -> Mesh {
    let (slices, stacks) = (slices.max(3), stacks.max(2));
    let axes = semi_axes.as_dvec3();
    let parameters = lat_long_parameters(slices, stacks, 0.0, &mut XorShift64Star::new(0));
    let units: Vec<DVec3> = parameters.iter().map(|&(t, p)| unit_sphere(t, p)).collect();
    let positions = units.iter().map(|&u| to_f32(u * axes)).collect();
    let normals = units
        .iter()
        .map(|&u| to_f32(ellipsoid_normal(axes, u)))
        .collect();
    build(positions, lat_long_indices(slices, stacks), Some(normals))
}

/// The point of a torus around the y axis at major angle `u` and minor angle `v`.
fn torus_point(major_radius: f64, minor_radius: f64, u: f64, v: f64) -> (DVec3, DVec3) {
    let (sin_u, cos_u) = u.sin_cos();
    let (sin_v, cos_v) = v.sin_cos();
    let normal = DVec3::new(cos_v * cos_u, sin_v, cos_v * sin_u);
    let center = DVec3::new(major_radius * cos_u, 0.0, major_radius * sin_u);
    (center + minor_radius * normal, normal)
}

/// Triangles of a periodic `major × minor` grid (vertex `(i, j)` at
/// `i·minor + j`), wound so that the torus parameterisation faces outward.
fn torus_indices(major: u32, minor: u32) -> Vec<[u32; 3]> {
    let index = |i: u32, j: u32| (i % major) * minor + j % minor;
    let mut indices = Vec::with_capacity(2 * (major * minor) as usize);
    for i in 0..major {
        for j in 0..minor {
            let (a, b) = (index(i, j), index(i, j + 1));
            let (c, d) = (index(i + 1, j + 1), index(i + 1, j));
            indices.push([a, b, c]);
            indices.push([a, c, d]);
        }
    }
    indices
}

/// A torus around the y axis: `major_segments` around the axis and
/// `minor_segments` around the tube (each at least 3),
/// `2·major_segments·minor_segments` triangles, exact normals. Closed by
/// index (no seam duplicates).
#[must_use]
pub fn torus(
    major_radius: f32,
    minor_radius: f32,
    major_segments: u32,
    minor_segments: u32,
) -> Mesh {
    let (major, minor) = (major_segments.max(3), minor_segments.max(3));
    let (big, small) = (f64::from(major_radius), f64::from(minor_radius));
    let mut positions = Vec::with_capacity((major * minor) as usize);
    let mut normals = Vec::with_capacity(positions.capacity());
    for i in 0..major {
        for j in 0..minor {
            let u = TAU * f64::from(i) / f64::from(major);
            let v = TAU * f64::from(j) / f64::from(minor);
            let (p, n) = torus_point(big, small, u, v);
            positions.push(to_f32(p));
            normals.push(to_f32(n));
        }
    }
    build(positions, torus_indices(major, minor), Some(normals))
}

/// The icosahedron's 20 faces over the 12 vertices of [`icosahedron_vertices`],
/// counter-clockwise seen from outside.
const ICOSAHEDRON_FACES: [[u32; 3]; 20] = [
    [0, 11, 5],
    [0, 5, 1],
    [0, 1, 7],
    [0, 7, 10],
    [0, 10, 11],
    [1, 5, 9],
    [5, 11, 4],
    [11, 10, 2],
    [10, 7, 6],
    [7, 1, 8],
    [3, 9, 4],
    [3, 4, 2],
    [3, 2, 6],
    [3, 6, 8],
    [3, 8, 9],
    [4, 9, 5],
    [2, 4, 11],
    [6, 2, 10],
    [8, 6, 7],
    [9, 8, 1],
];

fn icosahedron_vertices() -> Vec<DVec3> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .into_iter()
    .map(|(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect()
}

/// A geodesic sphere: the icosahedron (level 0, 20 triangles) with each
/// triangle split into four `level` times, `20·4^level` triangles, every
/// vertex on the sphere, exact normals. `level` is clamped to
/// [`MAX_ICOSPHERE_LEVEL`].
#[must_use]
pub fn icosphere(radius: f32, level: u32) -> Mesh {
    let mut units = icosahedron_vertices();
    let mut indices = ICOSAHEDRON_FACES.to_vec();
    for _ in 0..level.min(MAX_ICOSPHERE_LEVEL) {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::with_capacity(indices.len() * 3 / 2);
        let mut midpoint = |a: u32, b: u32, units: &mut Vec<DVec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                units.push((units[a as usize] + units[b as usize]).normalize());
                (units.len() - 1) as u32
            })
        };
        let mut finer = Vec::with_capacity(indices.len() * 4);
        for [a, b, c] in indices {
            let ab = midpoint(a, b, &mut units);
            let bc = midpoint(b, c, &mut units);
            let ca = midpoint(c, a, &mut units);
            finer.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        indices = finer;
    }
    let radius = f64::from(radius);
    let positions = units.iter().map(|&u| to_f32(u * radius)).collect();
    let normals = units.iter().map(|&u| to_f32(u)).collect();
    build(positions, indices, Some(normals))
}

/// The six face frames of an axis-aligned cube: outward normal `n` and
/// tangents `u`, `v` with `u × v = n`, so the corners `−u−v, +u−v, +u+v,
/// −u+v` run counter-clockwise seen from outside.
fn cube_faces() -> [(Vec3, Vec3, Vec3); 6] {
    [
        Vec3::X,
        Vec3::NEG_X,
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::Z,
        Vec3::NEG_Z,
    ]
    .map(|n| {
        let u = if n.x != 0.0 {
            Vec3::Y
        } else if n.y != 0.0 {
            Vec3::Z
        } else {
            Vec3::X
        };
        (n, u, n.cross(u))
    })
}

/// A cube of edge length `size` centred at the origin, with one vertex per
/// face corner (24 vertices) so each face has its flat normal; 12 triangles.
#[must_use]
pub fn cube(size: f32) -> Mesh {
    let half = 0.5 * size;
    let mut positions = Vec::with_capacity(24);
    let mut normals = Vec::with_capacity(24);
    let mut indices = Vec::with_capacity(12);
    for (n, u, v) in cube_faces() {
        let first = positions.len() as u32;
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            positions.push((n + su * u + sv * v) * half);
            normals.push(n);
        }
        indices.push([first, first + 1, first + 2]);
        indices.push([first, first + 2, first + 3]);
    }
    build(positions, indices, Some(normals))
}

/// A cube of edge length `size` centred at the origin with 8 shared vertices
/// and no normals: the test case for crease-aware normals and for weightings.
///
/// Vertex `k` sits at `(±, ±, ±)·size/2` with bit 0 of `k` choosing +x, bit
/// 1 +y and bit 2 +z. Each face is split along the diagonal from its
/// lowest-numbered vertex, so three diagonals end at vertices 0 and 7 and
/// exactly one at each of the other six: at those (vertex 1 = (+x, −y, −z),
/// say) the uniform mean of the incident triangle normals is `∝ (2, 1, 1)` in
/// the corner's frame, 19.47° from the true `(±1, ±1, ±1)/√3`, while angle and
/// Max weighting are exact (accuracy.md §1.4, CGAL issue #2047).
#[must_use]
pub fn cube_shared(size: f32) -> Mesh {
    let half = 0.5 * size;
    let positions = (0..8u32)
        .map(|k| {
            let sign = |bit: u32| if k & bit != 0 { half } else { -half };
            Vec3::new(sign(1), sign(2), sign(4))
        })
        .collect();
    let vertex =
        |p: Vec3| u32::from(p.x > 0.0) | u32::from(p.y > 0.0) << 1 | u32::from(p.z > 0.0) << 2;
    let mut indices = Vec::with_capacity(12);
    for (n, u, v) in cube_faces() {
        let mut corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(su, sv)| vertex(n + su * u + sv * v));
        // Start the (counter-clockwise) face at its lowest-numbered vertex.
        let lowest = (0..4).min_by_key(|&i| corners[i]).unwrap_or(0);
        corners.rotate_left(lowest);
        let [c0, c1, c2, c3] = corners;
        indices.push([c0, c1, c2]);
        indices.push([c0, c2, c3]);
    }
    build(positions, indices, None)
}

/// A square of edge length `size` in the plane y = 0, centred at the origin,
/// facing +y, split into `subdivisions × subdivisions` cells (at least 1) of
/// two triangles each: `(subdivisions + 1)²` vertices.
#[must_use]
pub fn plane(size: f32, subdivisions: u32) -> Mesh {
    let cells = subdivisions.max(1);
    let side = cells + 1;
    let coordinate = |i: u32| (f64::from(size) * (f64::from(i) / f64::from(cells) - 0.5)) as f32;
    let mut positions = Vec::with_capacity((side * side) as usize);
    for i in 0..side {
        for j in 0..side {
            positions.push(Vec3::new(coordinate(i), 0.0, coordinate(j)));
        }
    }
    let index = |i: u32, j: u32| i * side + j;
    let mut indices = Vec::with_capacity(2 * (cells * cells) as usize);
    for i in 0..cells {
        for j in 0..cells {
            let (a, b) = (index(i, j), index(i, j + 1));
            let (c, d) = (index(i + 1, j + 1), index(i + 1, j));
            indices.push([a, b, c]);
            indices.push([a, c, d]);
        }
    }
    let normals = vec![Vec3::Y; positions.len()];
    build(positions, indices, Some(normals))
}

/// An analytic surface of the normal-accuracy protocol (`accuracy.md` §6(1)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    /// The unit sphere, sampled on a lat-long grid of N stacks × 2N slices.
    Sphere,
    /// An ellipsoid with positive `semi_axes` along x, y, z (poles on y),
    /// sampled like the sphere. The protocol uses (1, 0.7, 0.4).
    Ellipsoid {
        /// Semi-axis lengths along x, y, z.
        semi_axes: Vec3,
    },
    /// A torus around the y axis, sampled on 2N (around the axis) × N (around
    /// the tube) cells. The protocol uses R = 1, r = 0.4.
    Torus {
        /// Distance from the axis to the tube's centre line, R.
        major_radius: f32,
        /// Radius of the tube, r.
        minor_radius: f32,
    },
    /// The height field z = 0.3·sin 2x·cos 3y on [−1, 1]², N × N cells, each
    /// split along a random diagonal.
    HeightField,
}

impl Surface {
    /// The four surfaces of the protocol with its parameters: the unit sphere,
    /// the ellipsoid (1, 0.7, 0.4), the torus R = 1, r = 0.4, the height field.
    pub const PROTOCOL: [Surface; 4] = [
        Surface::Sphere,
        Surface::Ellipsoid {
            semi_axes: Vec3::new(1.0, 0.7, 0.4),
        },
        Surface::Torus {
            major_radius: 1.0,
            minor_radius: 0.4,
        },
        Surface::HeightField,
    ];

    /// A short lowercase name for tables and CSV files: `sphere`,
    /// `ellipsoid`, `torus` or `height_field`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Surface::Sphere => "sphere",
            Surface::Ellipsoid { .. } => "ellipsoid",
            Surface::Torus { .. } => "torus",
            Surface::HeightField => "height_field",
        }
    }

    /// The jitter the protocol applies to this surface's "jittered" meshes:
    /// ±0.35 cell on the lat-long grids and the torus, ±0.3 cell on the height
    /// field.
    #[must_use]
    pub fn protocol_jitter(&self) -> f32 {
        match self {
            Surface::HeightField => 0.3,
            _ => 0.35,
        }
    }
}

/// A triangulated sample of a [`Surface`] with the exact normal at each vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledSurface {
    /// The triangulation, **without normals**: it is the input of the
    /// vertex-normal computation under test.
    pub mesh: Mesh,
    /// The analytic unit normal of the surface at each vertex, computed in f64
    /// from the vertex's stored (f32) position.
    pub exact_normals: Vec<Vec3>,
    /// Whether each vertex is interior: not a pole of a lat-long grid and not
    /// on the boundary of the height field. Errors are measured at these only.
    pub interior: Vec<bool>,
}

/// Samples `surface` on its grid with `n` cells per unit of resolution (the
/// protocol's N, at least 3): see [`Surface`] for each grid's shape. The
/// sphere at N gives 4N(N − 1) triangles (3 968 at N = 32).
///
/// `jitter` moves every vertex by a uniform random offset of up to ±`jitter`
/// cells along each parameter direction, then back onto the surface (poles
/// and the height field's boundary stay put; the height field keeps its
/// square domain). It is clamped to [0, 0.49] so no vertex can pass a
/// neighbour along a grid line; 0 gives the regular grid. Jitter that large
/// can still fold a few triangles (under 0.5 % at the protocol's ±0.35 cell),
/// exactly as in the protocol's own meshes. The random numbers
/// (xorshift64*, seeded with `seed`) are drawn in the same order whatever the
/// jitter, so the height field's random diagonals depend on `seed` only, and
/// the same arguments always give the same mesh.
#[must_use]
pub fn grid(surface: Surface, n: u32, jitter: f32, seed: u64) -> SampledSurface {
    let n = n.max(3);
    let jitter = if jitter.is_finite() {
        f64::from(jitter.clamp(0.0, 0.49))
    } else {
        0.0
    };
    let mut rng = XorShift64Star::new(seed);
    match surface {
        Surface::Sphere => sample_ellipsoid(DVec3::ONE, n, jitter, &mut rng),
        Surface::Ellipsoid { semi_axes } => {
            sample_ellipsoid(semi_axes.as_dvec3(), n, jitter, &mut rng)
        }
        Surface::Torus {
            major_radius,
            minor_radius,
        } => sample_torus(
            f64::from(major_radius),
            f64::from(minor_radius),
            n,
            jitter,
            &mut rng,
        ),
        Surface::HeightField => sample_height_field(n, jitter, &mut rng),
    }
}

fn sample_ellipsoid(axes: DVec3, n: u32, jitter: f64, rng: &mut XorShift64Star) -> SampledSurface {
    let (slices, stacks) = (2 * n, n);
    let parameters = lat_long_parameters(slices, stacks, jitter, rng);
    let positions: Vec<Vec3> = parameters
        .iter()
        .map(|&(t, p)| to_f32(unit_sphere(t, p) * axes))
        .collect();
    // The gradient of x²/a² + y²/b² + z²/c² at the stored point.
    let exact_normals = positions
        .iter()
        .map(|p| to_f32((p.as_dvec3() / (axes * axes)).normalize_or_zero()))
        .collect();
    let last = positions.len() - 1;
    let interior = (0..positions.len()).map(|v| v != 0 && v != last).collect();
    SampledSurface {
        mesh: build(positions, lat_long_indices(slices, stacks), None),
        exact_normals,
        interior,
    }
}

fn sample_torus(
    big: f64,
    small: f64,
    n: u32,
    jitter: f64,
    rng: &mut XorShift64Star,
) -> SampledSurface {
    let (major, minor) = (2 * n, n);
    let mut positions = Vec::with_capacity((major * minor) as usize);
    for i in 0..major {
        for j in 0..minor {
            let (du, dv) = (rng.symmetric(), rng.symmetric());
            let u = TAU * (f64::from(i) + jitter * du) / f64::from(major);
            let v = TAU * (f64::from(j) + jitter * dv) / f64::from(minor);
            positions.push(to_f32(torus_point(big, small, u, v).0));
        }
    }
    // The direction from the nearest point of the tube's centre circle.
    let exact_normals = positions
        .iter()
        .map(|p| {
            let p = p.as_dvec3();
            let center = DVec3::new(p.x, 0.0, p.z).normalize_or_zero() * big;
            to_f32((p - center).normalize_or_zero())
        })
        .collect();
    let interior = vec![true; positions.len()];
    SampledSurface {
        mesh: build(positions, torus_indices(major, minor), None),
        exact_normals,
        interior,
    }
}

/// z = 0.3·sin 2x·cos 3y and its gradient.
fn height(x: f64, y: f64) -> (f64, f64, f64) {
    let (s2, c2) = (2.0 * x).sin_cos();
    let (s3, c3) = (3.0 * y).sin_cos();
    (0.3 * s2 * c3, 0.6 * c2 * c3, -0.9 * s2 * s3)
}

fn sample_height_field(n: u32, jitter: f64, rng: &mut XorShift64Star) -> SampledSurface {
    let side = n + 1;
    let cell = 2.0 / f64::from(n);
    let mut positions = Vec::with_capacity((side * side) as usize);
    let mut interior = Vec::with_capacity(positions.capacity());
    for j in 0..side {
        for i in 0..side {
            let (dx, dy) = (rng.symmetric(), rng.symmetric());
            let inside = i > 0 && j > 0 && i < n && j < n;
            let shift = if inside { jitter * cell } else { 0.0 };
            let x = -1.0 + f64::from(i) * cell + shift * dx;
            let y = -1.0 + f64::from(j) * cell + shift * dy;
            positions.push(to_f32(DVec3::new(x, y, height(x, y).0)));
            interior.push(inside);
        }
    }
    let exact_normals = positions
        .iter()
        .map(|p| {
            let (_, dzdx, dzdy) = height(f64::from(p.x), f64::from(p.y));
            to_f32(DVec3::new(-dzdx, -dzdy, 1.0).normalize())
        })
        .collect();
    let index = |i: u32, j: u32| j * side + i;
    let mut indices = Vec::with_capacity(2 * (n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            // Counter-clockwise seen from +z.
            let (a, b) = (index(i, j), index(i + 1, j));
            let (c, d) = (index(i + 1, j + 1), index(i, j + 1));
            if rng.next_u64() & 1 == 0 {
                indices.extend([[a, b, c], [a, c, d]]);
            } else {
                indices.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    SampledSurface {
        mesh: build(positions, indices, None),
        exact_normals,
        interior,
    }
}

/// Marsaglia's xorshift64 with Vigna's multiplicative scramble: small,
/// deterministic and good enough for jitter.
struct XorShift64Star(u64);

impl XorShift64Star {
    fn new(seed: u64) -> Self {
        // The all-zero state is a fixed point; replace it.
        Self(if seed == 0 {
            0x9E37_79B9_7F4A_7C15
        } else {
            seed
        })
    }

    fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [−1, 1).
    fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every undirected edge is used by exactly two triangles, once in each
    /// direction: closed, manifold and consistently wound.
    fn is_closed(mesh: &Mesh) -> bool {
        let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
        for &[a, b, c] in mesh.indices() {
            for edge in [(a, b), (b, c), (c, a)] {
                *directed.entry(edge).or_default() += 1;
            }
        }
        directed
            .iter()
            .all(|(&(a, b), &count)| count == 1 && directed.get(&(b, a)) == Some(&1))
    }

    fn face_cross(mesh: &Mesh, [a, b, c]: [u32; 3]) -> (Vec3, Vec3) {
        let p = mesh.positions();
        let (a, b, c) = (p[a as usize], p[b as usize], p[c as usize]);
        ((b - a).cross(c - a), (a + b + c) / 3.0)
    }

    /// Every face normal points away from `inside(centroid)` and no
    /// triangle is degenerate.
    fn faces_outward(mesh: &Mesh, inside: impl Fn(Vec3) -> Vec3) -> bool {
        mesh.indices().iter().all(|&t| {
            let (cross, centroid) = face_cross(mesh, t);
            cross.length() > 1e-9 && cross.dot(centroid - inside(centroid)) > 0.0
        })
    }

    fn unit_normals(normals: &[Vec3]) -> bool {
        normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-6)
    }

    /// Each vertex normal agrees with the faces around it (for fine meshes).
    fn normals_agree_with_faces(mesh: &Mesh, min_cosine: f32) -> bool {
        let normals = mesh.normals().expect("normals");
        mesh.indices().iter().all(|&t| {
            let n = face_cross(mesh, t).0.normalize();
            t.iter().all(|&v| normals[v as usize].dot(n) > min_cosine)
        })
    }

    fn torus_core(big: f32) -> impl Fn(Vec3) -> Vec3 {
        move |p: Vec3| Vec3::new(p.x, 0.0, p.z).normalize() * big
    }

    #[test]
    fn triangle_and_vertex_counts() {
        assert_eq!(uv_sphere(1.0, 24, 12).triangle_count(), 528);
        assert_eq!(uv_sphere(1.0, 24, 12).vertex_count(), 2 + 24 * 11);
        assert_eq!(uv_sphere(1.0, 1, 1).triangle_count(), 2 * 3);
        assert_eq!(
            ellipsoid(Vec3::new(1.0, 0.7, 0.4), 10, 5).triangle_count(),
            2 * 10 * 4
        );
        for level in 0..4 {
            assert_eq!(
                icosphere(1.0, level).triangle_count(),
                20 * 4usize.pow(level)
            );
            assert_eq!(
                icosphere(1.0, level).vertex_count(),
                10 * 4usize.pow(level) + 2
            );
        }
        assert_eq!(torus(1.0, 0.3, 12, 8).triangle_count(), 2 * 12 * 8);
        assert_eq!(
            (cube(1.0).vertex_count(), cube(1.0).triangle_count()),
            (24, 12)
        );
        let shared = cube_shared(1.0);
        assert_eq!((shared.vertex_count(), shared.triangle_count()), (8, 12));
        assert!(shared.normals().is_none());
        assert_eq!(
            (plane(2.0, 4).vertex_count(), plane(2.0, 4).triangle_count()),
            (25, 32)
        );
        assert_eq!(plane(2.0, 0).triangle_count(), 2);
        // The accuracy protocol's "N": N stacks × 2N slices, 4N(N − 1) triangles.
        assert_eq!(
            grid(Surface::Sphere, 32, 0.35, 1).mesh.triangle_count(),
            3968
        );
        assert_eq!(
            grid(
                Surface::Torus {
                    major_radius: 1.0,
                    minor_radius: 0.4
                },
                8,
                0.0,
                1
            )
            .mesh
            .triangle_count(),
            2 * 16 * 8
        );
        assert_eq!(
            grid(Surface::HeightField, 8, 0.3, 1).mesh.triangle_count(),
            2 * 64
        );
    }

    #[test]
    fn closed_shapes_are_closed() {
        let closed = [
            uv_sphere(1.0, 24, 12),
            uv_sphere(2.0, 3, 2),
            ellipsoid(Vec3::new(1.0, 0.7, 0.4), 16, 9),
            icosphere(1.0, 0),
            icosphere(1.0, 3),
            torus(1.0, 0.4, 24, 12),
            cube_shared(2.0),
            grid(Surface::Sphere, 8, 0.35, 3).mesh,
            grid(
                Surface::Ellipsoid {
                    semi_axes: Vec3::new(1.0, 0.7, 0.4),
                },
                8,
                0.35,
                3,
            )
            .mesh,
            grid(
                Surface::Torus {
                    major_radius: 1.0,
                    minor_radius: 0.4,
                },
                8,
                0.35,
                3,
            )
            .mesh,
        ];
        for (i, mesh) in closed.iter().enumerate() {
            assert!(is_closed(mesh), "mesh {i} is not closed");
        }
        // The per-face cube is closed only by position, and the plane is open.
        assert!(!is_closed(&cube(1.0)));
        assert!(!is_closed(&plane(1.0, 2)));
    }

    #[test]
    fn the_closedness_check_detects_a_hole_and_a_flipped_face() {
        let sphere = uv_sphere(1.0, 8, 4);
        let mut indices = sphere.indices().to_vec();
        indices.pop();
        let holed = Mesh::new(sphere.positions().to_vec(), indices.clone()).unwrap();
        assert!(!is_closed(&holed));
        let last = sphere.indices()[sphere.triangle_count() - 1];
        indices.push([last[0], last[2], last[1]]);
        let flipped = Mesh::new(sphere.positions().to_vec(), indices).unwrap();
        assert!(!is_closed(&flipped));
        assert!(!faces_outward(&flipped, |_| Vec3::ZERO));
    }

    #[test]
    fn faces_point_outward_and_are_not_degenerate() {
        let origin = |_| Vec3::ZERO;
        assert!(faces_outward(&uv_sphere(1.0, 24, 12), origin));
        assert!(faces_outward(&uv_sphere(0.01, 5, 3), origin));
        assert!(faces_outward(
            &ellipsoid(Vec3::new(1.0, 0.7, 0.4), 24, 12),
            origin
        ));
        assert!(faces_outward(&icosphere(1.0, 3), origin));
        assert!(faces_outward(&cube(2.0), origin));
        assert!(faces_outward(&cube_shared(2.0), origin));
        assert!(faces_outward(&torus(1.0, 0.4, 24, 12), torus_core(1.0)));
        assert!(faces_outward(&plane(3.0, 3), |c| c - Vec3::Y));
        assert!(faces_outward(
            &grid(Surface::Sphere, 16, 0.0, 1).mesh,
            origin
        ));
        assert!(faces_outward(
            &grid(Surface::HeightField, 16, 0.0, 1).mesh,
            |c| c - Vec3::Z
        ));
    }

    /// Jitter of ±0.35 cell can fold a few triangles (the protocol's meshes
    /// have them too: accuracy.md §1.4 counts 63 of 65 024 on the jittered
    /// sphere at N = 128), but only a few, and none is degenerate.
    #[test]
    fn jittered_grids_fold_only_a_few_triangles() {
        let folded = |mesh: &Mesh, inside: &dyn Fn(Vec3) -> Vec3| {
            let mut count = 0;
            for &t in mesh.indices() {
                let (cross, centroid) = face_cross(mesh, t);
                assert!(cross.length() > 1e-12);
                count += usize::from(cross.dot(centroid - inside(centroid)) <= 0.0);
            }
            count
        };
        let sphere = grid(Surface::Sphere, 64, 0.35, 1).mesh;
        let sphere_folds = folded(&sphere, &|_| Vec3::ZERO);
        assert!(
            sphere_folds * 200 < sphere.triangle_count(),
            "{sphere_folds}"
        );
        let field = grid(Surface::HeightField, 64, 0.3, 1).mesh;
        let field_folds = folded(&field, &|c| c - Vec3::Z);
        assert!(field_folds * 200 < field.triangle_count(), "{field_folds}");
        assert_eq!(
            folded(&grid(Surface::Sphere, 64, 0.0, 1).mesh, &|_| Vec3::ZERO),
            0
        );
    }

    #[test]
    fn normals_are_exact_and_unit_length() {
        let sphere = uv_sphere(2.0, 24, 12);
        let normals = sphere.normals().unwrap();
        assert!(unit_normals(normals));
        for (p, n) in sphere.positions().iter().zip(normals) {
            assert!((*p / 2.0 - *n).length() < 1e-6);
        }
        let axes = Vec3::new(1.0, 0.7, 0.4);
        let egg = ellipsoid(axes, 24, 12);
        for (p, n) in egg.positions().iter().zip(egg.normals().unwrap()) {
            assert!(n.cross((*p / (axes * axes)).normalize()).length() < 1e-5);
        }
        let ring = torus(1.0, 0.4, 24, 12);
        for (p, n) in ring.positions().iter().zip(ring.normals().unwrap()) {
            assert!(((*p - torus_core(1.0)(*p)).normalize() - *n).length() < 1e-5);
        }
        let ico = icosphere(3.0, 2);
        for (p, n) in ico.positions().iter().zip(ico.normals().unwrap()) {
            assert!((*p / 3.0 - *n).length() < 1e-6 && (p.length() - 3.0).abs() < 1e-5);
        }
        for mesh in [&sphere, &egg, &ring, &ico, &cube(1.0), &plane(1.0, 3)] {
            assert!(unit_normals(mesh.normals().unwrap()));
            assert!(normals_agree_with_faces(mesh, 0.5));
        }
        // Flat faces: every cube normal equals its face normal.
        assert!(normals_agree_with_faces(&cube(1.0), 1.0 - 1e-6));
    }

    #[test]
    fn the_shared_cube_has_asymmetric_corners() {
        let cube = cube_shared(1.0);
        let mut diagonals = [0; 8];
        // Within each face's pair of triangles, the shared edge is the diagonal.
        for pair in cube.indices().chunks(2) {
            let [a, _, c] = pair[0];
            assert_eq!((pair[1][0], pair[1][1]), (a, c));
            diagonals[a as usize] += 1;
            diagonals[c as usize] += 1;
        }
        assert_eq!(diagonals, [3, 1, 1, 1, 1, 1, 1, 3]);
        assert_eq!(cube.positions()[1], Vec3::new(0.5, -0.5, -0.5));
    }

    #[test]
    fn grid_is_deterministic_and_seeded() {
        let torus = Surface::Torus {
            major_radius: 1.0,
            minor_radius: 0.4,
        };
        for surface in Surface::PROTOCOL.into_iter().chain([torus]) {
            let a = grid(surface, 8, surface.protocol_jitter(), 7);
            assert_eq!(
                a,
                grid(surface, 8, surface.protocol_jitter(), 7),
                "{}",
                surface.name()
            );
            assert_ne!(
                a.mesh,
                grid(surface, 8, surface.protocol_jitter(), 8).mesh,
                "{}",
                surface.name()
            );
            assert!(a.mesh.normals().is_none());
            assert_eq!(a.exact_normals.len(), a.mesh.vertex_count());
            assert_eq!(a.interior.len(), a.mesh.vertex_count());
            assert!(unit_normals(&a.exact_normals), "{}", surface.name());
        }
        // Without jitter the sphere grid is uv_sphere(1, 2N, N).
        let regular = grid(Surface::Sphere, 8, 0.0, 99);
        assert_eq!(regular.mesh.positions(), uv_sphere(1.0, 16, 8).positions());
        assert_eq!(regular.mesh.indices(), uv_sphere(1.0, 16, 8).indices());
        // The height field's diagonals depend on the seed, not on the jitter.
        let flat = grid(Surface::HeightField, 8, 0.0, 5).mesh;
        let jittered = grid(Surface::HeightField, 8, 0.3, 5).mesh;
        assert_eq!(flat.indices(), jittered.indices());
        assert_ne!(flat.positions(), jittered.positions());
        assert_ne!(
            flat.indices(),
            grid(Surface::HeightField, 8, 0.0, 6).mesh.indices()
        );
    }

    #[test]
    fn jittered_vertices_stay_on_their_surfaces_with_exact_normals() {
        let axes = Vec3::new(1.0, 0.7, 0.4);
        let sphere = grid(Surface::Sphere, 16, 0.35, 11);
        let egg = grid(Surface::Ellipsoid { semi_axes: axes }, 16, 0.35, 11);
        let ring = grid(
            Surface::Torus {
                major_radius: 1.0,
                minor_radius: 0.4,
            },
            16,
            0.35,
            11,
        );
        let field = grid(Surface::HeightField, 16, 0.3, 11);
        for (p, n) in sphere.mesh.positions().iter().zip(&sphere.exact_normals) {
            assert!((p.length() - 1.0).abs() < 1e-6 && (*p - *n).length() < 1e-6);
        }
        for (p, n) in egg.mesh.positions().iter().zip(&egg.exact_normals) {
            assert!(((*p / axes).length() - 1.0).abs() < 1e-6);
            assert!(n.cross(*p / (axes * axes)).length() < 1e-5);
        }
        for (p, n) in ring.mesh.positions().iter().zip(&ring.exact_normals) {
            let from_core = *p - torus_core(1.0)(*p);
            assert!((from_core.length() - 0.4).abs() < 1e-6);
            assert!((from_core / 0.4 - *n).length() < 1e-5);
        }
        for (p, n) in field.mesh.positions().iter().zip(&field.exact_normals) {
            let (x, y) = (f64::from(p.x), f64::from(p.y));
            let (z, dx, dy) = height(x, y);
            assert!((f64::from(p.z) - z).abs() < 1e-6 && p.x.abs() <= 1.0 && p.y.abs() <= 1.0);
            let expected = DVec3::new(-dx, -dy, 1.0).normalize().as_vec3();
            assert!((*n - expected).length() < 1e-6);
        }
        // The jitter really moved the vertices, by at most the requested amount.
        let regular = grid(Surface::Sphere, 16, 0.0, 11);
        let moved = sphere.mesh.positions().iter().zip(regular.mesh.positions());
        let largest = moved.map(|(a, b)| (*a - *b).length()).fold(0.0, f32::max);
        let cell = core::f32::consts::PI / 16.0;
        assert!(
            largest > 0.1 * cell && largest < 0.35 * cell * 2f32.sqrt() + 1e-6,
            "{largest}"
        );
    }

    #[test]
    fn interior_excludes_poles_and_boundary() {
        let sphere = grid(Surface::Sphere, 8, 0.35, 1);
        let last = sphere.interior.len() - 1;
        assert!(!sphere.interior[0] && !sphere.interior[last]);
        assert_eq!(sphere.interior.iter().filter(|&&i| i).count(), 16 * 7);
        let field = grid(Surface::HeightField, 8, 0.3, 1);
        assert_eq!(field.interior.iter().filter(|&&i| i).count(), 7 * 7);
        for (p, &inside) in field.mesh.positions().iter().zip(&field.interior) {
            let on_edge = p.x.abs() == 1.0 || p.y.abs() == 1.0;
            assert_eq!(inside, !on_edge, "{p}");
        }
        let ring = grid(
            Surface::Torus {
                major_radius: 1.0,
                minor_radius: 0.4,
            },
            8,
            0.35,
            1,
        );
        assert!(ring.interior.iter().all(|&i| i));
    }

    #[test]
    fn jitter_is_clamped() {
        let wild = grid(Surface::Sphere, 8, 5.0, 3);
        assert_eq!(wild, grid(Surface::Sphere, 8, 0.49, 3));
        assert_eq!(
            grid(Surface::Sphere, 8, f32::NAN, 3),
            grid(Surface::Sphere, 8, 0.0, 3)
        );
        assert_eq!(
            grid(Surface::Sphere, 1, 0.0, 3),
            grid(Surface::Sphere, 3, 0.0, 3)
        );
    }
}
