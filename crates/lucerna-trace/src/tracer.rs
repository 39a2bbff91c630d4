//! The tracer: scene preparation (BVHs built once), closest-hit queries and
//! the supersampled reference image.

use glam::{DVec3, Vec3};
use lucerna_raster::{Buffer2d, CullMode};
use lucerna_reflection::{Light, Specular, shade};
use lucerna_shading::{Camera, Encoding, MAX_DIMENSION, Scene, encode_frame, scene_camera};
use rayon::prelude::*;

use crate::mesh::TracedMesh;
use crate::ray::{PrimaryRays, Ray};
use crate::surface::{Analytic, Facing, Shape, Surface};
use crate::{MAX_SAMPLES_PER_AXIS, TraceError};

/// Where the k × k samples of a pixel lie inside their strata.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SamplePattern {
    /// The centre of each of the k × k equal cells of the pixel: sample
    /// `(i, j)` at `(x + (i + 0.5)/k, y + (j + 0.5)/k)`. These are exactly
    /// the pixel centres of the rasterizer's `ssaa = k` frame (rendered
    /// k× larger, then box-filtered), so both images sample the same points.
    /// The default.
    #[default]
    Centered,
    /// One uniformly random point in each cell, from a hash of
    /// `(seed, x, y, i, j)` (SplitMix64): deterministic, independent of the
    /// thread count and of the image size.
    Jittered {
        /// The seed.
        seed: u64,
    },
}

/// How a reference image is sampled and shaded. The shading options mean
/// what the same-named fields of `lucerna_shading::RenderOptions` mean.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceOptions {
    /// Width in pixels (1..=`lucerna_shading::MAX_DIMENSION`).
    pub width: u32,
    /// Height in pixels (1..=`lucerna_shading::MAX_DIMENSION`).
    pub height: u32,
    /// Samples per pixel along each axis, k (1..=[`MAX_SAMPLES_PER_AXIS`]);
    /// k² samples per pixel.
    pub samples_per_axis: u32,
    /// Where the samples lie in their cells.
    pub pattern: SamplePattern,
    /// The specular term (`r·v` or Blinn's `n·h`).
    pub specular: Specular,
    /// Back faces are lit with the negated normal (otherwise as they are).
    pub two_sided: bool,
    /// Faces skipped by their facing (a culled hit lets the ray go on).
    pub cull: CullMode,
    /// Linear colour of samples that hit nothing (clamped to [0, 1]).
    pub background: Vec3,
}

impl Default for TraceOptions {
    /// 256 × 256, 4 × 4 centred samples, `r·v`, one-sided, no culling,
    /// black: the §2.1 protocol of the accuracy notes.
    fn default() -> Self {
        TraceOptions {
            width: 256,
            height: 256,
            samples_per_axis: 4,
            pattern: SamplePattern::Centered,
            specular: Specular::default(),
            two_sided: false,
            cull: CullMode::None,
            background: Vec3::ZERO,
        }
    }
}

impl TraceOptions {
    /// Checks every field's range.
    ///
    /// # Errors
    /// [`TraceError::InvalidSize`], [`TraceError::InvalidSamples`] or
    /// [`TraceError::InvalidBackground`].
    pub fn validate(&self) -> Result<(), TraceError> {
        let size_ok = |v: u32| (1..=MAX_DIMENSION).contains(&v);
        if !size_ok(self.width) || !size_ok(self.height) {
            return Err(TraceError::InvalidSize {
                width: self.width,
                height: self.height,
            });
        }
        if !(1..=MAX_SAMPLES_PER_AXIS).contains(&self.samples_per_axis) {
            return Err(TraceError::InvalidSamples(self.samples_per_axis));
        }
        if !self.background.is_finite() {
            return Err(TraceError::InvalidBackground);
        }
        Ok(())
    }

    /// Samples per pixel, k².
    #[must_use]
    pub fn samples_per_pixel(&self) -> u32 {
        self.samples_per_axis * self.samples_per_axis
    }
}

/// The closest hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter (world units from the ray's origin).
    pub t: f64,
    /// World position (for analytic shapes, projected onto the exact
    /// surface; for meshes, interpolated with the barycentrics).
    pub position: DVec3,
    /// Unit shading normal, outward (never flipped for back faces): exact
    /// for analytic shapes, interpolated and renormalised for meshes.
    pub normal: DVec3,
    /// The ray hit the outside (analytic) or the counter-clockwise side
    /// (mesh) of the surface.
    pub front_facing: bool,
    /// Index of the surface in the tracer.
    pub surface: u32,
    /// For a mesh, the index of the hit triangle in the mesh's index list.
    pub triangle: Option<u32>,
}

/// A supersampled reference image.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceImage {
    /// Linear RGB, each sample clamped to [0, 1] and box-filtered.
    pub linear: Buffer2d<Vec3>,
    /// Per pixel, how many of its samples hit a surface.
    pub coverage: Buffer2d<u16>,
    /// Samples per pixel, k².
    pub samples_per_pixel: u32,
}

impl TraceImage {
    /// Whether every sample of pixel `(x, y)` hit a surface.
    #[must_use]
    pub fn is_interior(&self, x: u32, y: u32) -> bool {
        u32::from(self.coverage.get(x, y)) == self.samples_per_pixel
    }

    /// The interior mask, row-major: `true` where every sample hit.
    #[must_use]
    pub fn interior_mask(&self) -> Vec<bool> {
        self.coverage
            .as_slice()
            .iter()
            .map(|&c| u32::from(c) == self.samples_per_pixel)
            .collect()
    }

    /// The image encoded to opaque RGBA8 with the rasterizer's encoder.
    #[must_use]
    pub fn encode(&self, encoding: Encoding) -> Vec<[u8; 4]> {
        encode_frame(&self.linear, encoding)
    }
}

/// "Interior = all samples hit in both images": the pixel-wise AND of two
/// interior masks.
///
/// # Errors
/// [`TraceError::SizeMismatch`] if the images differ in size.
pub fn interior_in_both(a: &TraceImage, b: &TraceImage) -> Result<Vec<bool>, TraceError> {
    let (ma, mb) = (a.interior_mask(), b.interior_mask());
    if ma.len() != mb.len() || a.linear.width() != b.linear.width() {
        return Err(TraceError::SizeMismatch {
            expected: ma.len(),
            found: mb.len(),
        });
    }
    Ok(ma.iter().zip(&mb).map(|(&x, &y)| x && y).collect())
}

enum Prepared {
    Analytic(Analytic),
    Mesh(TracedMesh),
}

/// A scene prepared for ray casting: analytic shapes in `f64`, every mesh
/// in world space with its BVH (built once, in [`Tracer::new`]).
pub struct Tracer {
    surfaces: Vec<Surface>,
    prepared: Vec<Prepared>,
    lights: Vec<Light>,
    camera: Camera,
}

impl std::fmt::Debug for Tracer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tracer")
            .field("surfaces", &self.surfaces.len())
            .field("lights", &self.lights.len())
            .field("camera", &self.camera)
            .finish()
    }
}

impl Tracer {
    /// Prepares `surfaces` (building one BVH per mesh), lit by `lights` and
    /// seen by `camera`.
    #[must_use]
    pub fn new(surfaces: Vec<Surface>, lights: Vec<Light>, camera: Camera) -> Tracer {
        let prepared = surfaces
            .iter()
            .map(|s| match s.shape() {
                Shape::Mesh(mesh) => Prepared::Mesh(TracedMesh::new(mesh, s.world_from_object())),
                _ => Prepared::Analytic(
                    Analytic::prepare(s).expect("every non-mesh shape is analytic"),
                ),
            })
            .collect();
        Tracer {
            surfaces,
            prepared,
            lights,
            camera,
        }
    }

    /// The mesh truth of a rasterizer scene: every object as a mesh surface,
    /// the scene's lights, and the camera the rasterizer would use at this
    /// aspect ratio (`lucerna_shading::scene_camera`).
    ///
    /// # Errors
    /// [`TraceError::SingularTransform`] for an object whose transform is
    /// not finite and invertible.
    pub fn from_scene(scene: &Scene, aspect: f32) -> Result<Tracer, TraceError> {
        let surfaces = scene
            .objects
            .iter()
            .map(|o| Surface::new(Shape::Mesh(o.mesh.clone()), o.material, o.world_from_object))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Tracer::new(
            surfaces,
            scene.lights.clone(),
            scene_camera(scene, aspect),
        ))
    }

    /// The camera.
    #[must_use]
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The surfaces, in index order.
    #[must_use]
    pub fn surfaces(&self) -> &[Surface] {
        &self.surfaces
    }

    /// Total number of mesh triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.prepared
            .iter()
            .map(|p| match p {
                Prepared::Mesh(m) => m.triangle_count(),
                Prepared::Analytic(_) => 0,
            })
            .sum()
    }

    /// The closest hit along `ray` that `cull` keeps. Equal `t` on two
    /// surfaces goes to the lower surface index.
    #[must_use]
    pub fn intersect(&self, ray: &Ray, cull: CullMode) -> Option<Hit> {
        let facing = match cull {
            CullMode::None => Facing::Any,
            CullMode::Back => Facing::FrontOnly,
            CullMode::Front => Facing::BackOnly,
        };
        let mut best: Option<Hit> = None;
        for (index, prepared) in self.prepared.iter().enumerate() {
            let t_max = best.map_or(ray.t_max, |h| h.t);
            let hit = match prepared {
                Prepared::Analytic(shape) => shape.intersect(ray, t_max, facing).map(|h| Hit {
                    t: h.t,
                    position: h.position,
                    normal: h.normal,
                    front_facing: h.front_facing,
                    surface: index as u32,
                    triangle: None,
                }),
                Prepared::Mesh(mesh) => mesh.intersect(ray, t_max, facing).map(|h| {
                    let (position, normal) = mesh.surface_at(&h);
                    Hit {
                        t: h.t,
                        position,
                        normal,
                        front_facing: h.front_facing,
                        surface: index as u32,
                        triangle: Some(h.triangle),
                    }
                }),
            };
            if let Some(hit) = hit
                && best.is_none_or(|b| hit.t < b.t)
            {
                best = Some(hit);
            }
        }
        best
    }

    /// The shaded, clamped colour of one hit: `lucerna_reflection::shade`
    /// with the camera's eye, the normal negated on a back face when
    /// `two_sided`.
    #[must_use]
    pub fn shade_hit(&self, hit: &Hit, specular: Specular, two_sided: bool) -> Vec3 {
        let normal = if two_sided && !hit.front_facing {
            -hit.normal
        } else {
            hit.normal
        };
        let material = self.surfaces[hit.surface as usize].material();
        shade(
            material,
            &self.lights,
            specular,
            hit.position.as_vec3(),
            normal.as_vec3(),
            self.camera.eye,
        )
        .clamp(Vec3::ZERO, Vec3::ONE)
    }

    /// The reference image: per pixel, k × k samples (see
    /// [`SamplePattern`]), each shaded and clamped to [0, 1] (or the
    /// background where it misses), averaged in linear light (box filter).
    /// Rows in parallel on the current rayon pool; bit-identical for any
    /// thread count.
    ///
    /// # Errors
    /// The errors of [`TraceOptions::validate`].
    pub fn render(&self, options: &TraceOptions) -> Result<TraceImage, TraceError> {
        options.validate()?;
        let (width, height) = (options.width, options.height);
        let k = options.samples_per_axis;
        let rays = PrimaryRays::new(&self.camera, width, height);
        let background = options.background.clamp(Vec3::ZERO, Vec3::ONE);
        let mut linear = Buffer2d::new(width, height, Vec3::ZERO);
        let mut coverage = Buffer2d::new(width, height, 0u16);
        let inverse_k = 1.0 / f64::from(k);
        let scale = 1.0 / f64::from(k * k);
        linear
            .as_mut_slice()
            .par_chunks_mut(width as usize)
            .zip(coverage.as_mut_slice().par_chunks_mut(width as usize))
            .enumerate()
            .for_each(|(y, (colour_row, coverage_row))| {
                let y = y as u32;
                for (x, (colour, count)) in colour_row.iter_mut().zip(coverage_row).enumerate() {
                    let x = x as u32;
                    let mut sum = DVec3::ZERO;
                    let mut hits = 0u16;
                    for j in 0..k {
                        for i in 0..k {
                            let (u, v) = options.pattern.offset(x, y, i, j);
                            let px = f64::from(x) + (f64::from(i) + u) * inverse_k;
                            let py = f64::from(y) + (f64::from(j) + v) * inverse_k;
                            let ray = rays.through(px, py);
                            let sample = match self.intersect(&ray, options.cull) {
                                Some(hit) => {
                                    hits += 1;
                                    self.shade_hit(&hit, options.specular, options.two_sided)
                                }
                                None => background,
                            };
                            sum += sample.as_dvec3();
                        }
                    }
                    *colour = (sum * scale).as_vec3();
                    *count = hits;
                }
            });
        Ok(TraceImage {
            linear,
            coverage,
            samples_per_pixel: k * k,
        })
    }
}

impl SamplePattern {
    /// The sample's offset inside its cell, in [0, 1)².
    #[inline]
    pub(crate) fn offset(self, x: u32, y: u32, i: u32, j: u32) -> (f64, f64) {
        match self {
            SamplePattern::Centered => (0.5, 0.5),
            SamplePattern::Jittered { seed } => {
                let key = (u64::from(x) << 40)
                    ^ (u64::from(y) << 16)
                    ^ (u64::from(i) << 8)
                    ^ u64::from(j);
                let a = splitmix64(seed ^ splitmix64(key));
                let b = splitmix64(a);
                (unit_f64(a), unit_f64(b))
            }
        }
    }
}

/// SplitMix64's output function.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The top 53 bits as a float in [0, 1).
fn unit_f64(x: u64) -> f64 {
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}
