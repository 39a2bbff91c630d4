//! Triangle meshes: an obvhs CWBVH over padded triangle boxes for culling,
//! and a watertight ray–triangle test in `f64` for the hits.

use std::time::Duration;

use glam::{DVec3, Mat3, Mat4, Vec3, Vec3A};
use lucerna_mesh::{Mesh, Weighting};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb as BvhAabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::ray::{Ray as BvhRay, RayHit};

use crate::ray::Ray;
use crate::surface::Facing;

/// How far behind the ray's origin the `f32` BVH ray starts, in world units:
/// obvhs's node test ignores hits closer than 1e-4 to its ray's origin.
const BVH_BACKOFF: f64 = 1.0e-3;

/// A mesh in world space, ready to be ray cast.
pub(crate) struct TracedMesh {
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    bvh: Option<CwBvh>,
}

/// A mesh hit.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MeshHit {
    pub(crate) t: f64,
    pub(crate) triangle: u32,
    pub(crate) barycentric: DVec3,
    pub(crate) front_facing: bool,
}

impl TracedMesh {
    /// World-space positions and normals computed exactly as the
    /// rasterizer's vertex stage computes them (in `f32`, positions by
    /// `world_from_object`, normals by its inverse transpose, renormalised,
    /// winding flipped for a mirroring transform), then widened to `f64`;
    /// the BVH is built once, here.
    pub(crate) fn new(mesh: &Mesh, world_from_object: Mat4) -> TracedMesh {
        let identity = world_from_object == Mat4::IDENTITY;
        let normals_f32: Vec<Vec3> = match mesh.normals() {
            Some(n) => n.to_vec(),
            None => mesh.vertex_normals(Weighting::default()),
        };
        let linear = Mat3::from_mat4(world_from_object);
        // As the rasterizer: the inverse transpose, or the matrix itself when
        // it is singular in f32.
        let det = linear.determinant();
        let normal_matrix = if det.is_finite() && det.abs() > f32::MIN_POSITIVE {
            linear.inverse().transpose()
        } else {
            linear
        };
        let positions: Vec<DVec3> = mesh
            .positions()
            .iter()
            .map(|&p| {
                if identity {
                    p.as_dvec3()
                } else {
                    world_from_object.transform_point3(p).as_dvec3()
                }
            })
            .collect();
        let normals = normals_f32
            .iter()
            .map(|&n| {
                if identity {
                    n.as_dvec3()
                } else {
                    (normal_matrix * n).normalize_or_zero().as_dvec3()
                }
            })
            .collect();
        let flip = det < 0.0;
        let triangles: Vec<[u32; 3]> = mesh
            .indices()
            .iter()
            .map(|&[a, b, c]| if flip { [a, c, b] } else { [a, b, c] })
            .collect();
        let bvh = (!triangles.is_empty()).then(|| build_bvh(&positions, &triangles));
        TracedMesh {
            positions,
            normals,
            triangles,
            bvh,
        }
    }

    /// The nearest accepted hit with `t` in `[ray.t_min, t_max]`. Ties in
    /// `t` (a ray through a shared edge or vertex) go to the lower triangle
    /// index among those the traversal visits, which is fixed by the BVH.
    pub(crate) fn intersect(&self, ray: &Ray, t_max: f64, facing: Facing) -> Option<MeshHit> {
        let bvh = self.bvh.as_ref()?;
        let shear = Shear::new(ray.direction);
        let bvh_origin = ray.origin - BVH_BACKOFF * ray.direction;
        let bvh_ray = BvhRay::new(
            Vec3A::from(bvh_origin.as_vec3()),
            Vec3A::from(ray.direction.as_vec3()),
            0.0,
            ((t_max + BVH_BACKOFF) as f32).next_up(),
        );
        let mut best: Option<MeshHit> = None;
        let mut hit = RayHit::none();
        bvh.ray_traverse(bvh_ray, &mut hit, |_, id| {
            let triangle = bvh.primitive_indices[id];
            let [a, b, c] = self.triangles[triangle as usize].map(|i| i as usize);
            let (p0, p1, p2) = (self.positions[a], self.positions[b], self.positions[c]);
            let limit = best.map_or(t_max, |h| h.t);
            let Some((t, barycentric)) = watertight(ray, &shear, p0, p1, p2, limit) else {
                return f32::INFINITY;
            };
            if t < ray.t_min {
                return f32::INFINITY;
            }
            let front_facing = (p1 - p0).cross(p2 - p0).dot(ray.direction) < 0.0;
            if !facing.accepts(front_facing) {
                return f32::INFINITY;
            }
            let better = match best {
                None => true,
                Some(h) => t < h.t || (t == h.t && triangle < h.triangle),
            };
            if better {
                best = Some(MeshHit {
                    t,
                    triangle,
                    barycentric,
                    front_facing,
                });
            }
            ((best.map_or(t, |h| h.t) + BVH_BACKOFF) as f32).next_up()
        });
        best
    }

    /// World position and renormalised interpolated normal at a hit (the
    /// geometric normal where the interpolated one vanishes).
    pub(crate) fn surface_at(&self, hit: &MeshHit) -> (DVec3, DVec3) {
        let [a, b, c] = self.triangles[hit.triangle as usize].map(|i| i as usize);
        let w = hit.barycentric;
        let position = self.positions[a] * w.x + self.positions[b] * w.y + self.positions[c] * w.z;
        let normal = (self.normals[a] * w.x + self.normals[b] * w.y + self.normals[c] * w.z)
            .normalize_or_zero();
        let normal = if normal == DVec3::ZERO {
            (self.positions[b] - self.positions[a])
                .cross(self.positions[c] - self.positions[a])
                .normalize_or_zero()
        } else {
            normal
        };
        (position, normal)
    }

    /// Number of triangles.
    pub(crate) fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
}

/// Triangle boxes padded by a small multiple of the scene's extent, so the
/// `f32` slab tests of the traversal cannot cull a triangle that the `f64`
/// test would hit.
fn build_bvh(positions: &[DVec3], triangles: &[[u32; 3]]) -> CwBvh {
    let extent = positions
        .iter()
        .fold(0.0f64, |m, p| m.max(p.abs().max_element()));
    let pad = (1.0e-5 * extent).max(1.0e-9) as f32;
    let boxes: Vec<BvhAabb> = triangles
        .iter()
        .map(|&[a, b, c]| {
            let (p0, p1, p2) = (
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            let min = p0.min(p1).min(p2).as_vec3();
            let max = p0.max(p1).max(p2).as_vec3();
            BvhAabb::new(
                Vec3A::from(min - Vec3::splat(pad)),
                Vec3A::from(max + Vec3::splat(pad)),
            )
        })
        .collect();
    build_cwbvh(
        &boxes,
        BvhBuildParams::medium_build(),
        &mut Duration::default(),
    )
}

/// The per-ray part of the watertight test (Woop, Benthin & Wald 2013, as
/// in pbrt-v4): the axis permutation that makes the direction's largest
/// component z, and the shear that maps the direction to +z.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shear {
    pub(crate) kx: usize,
    pub(crate) ky: usize,
    pub(crate) kz: usize,
    pub(crate) sx: f64,
    pub(crate) sy: f64,
    pub(crate) sz: f64,
}

impl Shear {
    pub(crate) fn new(direction: DVec3) -> Shear {
        let kz = direction.abs().max_position();
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        let d = [direction[kx], direction[ky], direction[kz]];
        Shear {
            kx,
            ky,
            kz,
            sx: -d[0] / d[2],
            sy: -d[1] / d[2],
            sz: 1.0 / d[2],
        }
    }
}

/// Ray–triangle intersection without cracks between triangles that share an
/// edge: the three edge functions are evaluated in a ray-aligned frame, so a
/// shared edge gets the same value (up to sign) from both triangles, and a
/// point on an edge (value 0) counts for both. Returns `t` and the
/// barycentrics of `p0, p1, p2`, for `0 < t <= t_max` and a
/// non-degenerate projection.
pub(crate) fn watertight(
    ray: &Ray,
    shear: &Shear,
    p0: DVec3,
    p1: DVec3,
    p2: DVec3,
    t_max: f64,
) -> Option<(f64, DVec3)> {
    let permute = |p: DVec3| {
        let q = p - ray.origin;
        let z = q[shear.kz];
        DVec3::new(q[shear.kx] + shear.sx * z, q[shear.ky] + shear.sy * z, z)
    };
    let (a, b, c) = (permute(p0), permute(p1), permute(p2));
    let e0 = b.x * c.y - b.y * c.x;
    let e1 = c.x * a.y - c.y * a.x;
    let e2 = a.x * b.y - a.y * b.x;
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return None;
    }
    let det = e0 + e1 + e2;
    if det == 0.0 {
        return None;
    }
    let t_scaled = (e0 * a.z + e1 * b.z + e2 * c.z) * shear.sz;
    if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
        return None;
    }
    if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
        return None;
    }
    let inverse = 1.0 / det;
    Some((
        t_scaled * inverse,
        DVec3::new(e0 * inverse, e1 * inverse, e2 * inverse),
    ))
}
