//! What the chart measures: the shading variants, the meshes (cases) and
//! their ground truth, and one measured point per (case, variant).
//!
//! Adding a method to the chart is one more entry in [`VARIANTS`]; adding a
//! mesh family is one more constructor in [`Plan::cases`].

use std::path::Path;
use std::time::Instant;

use glam::{Mat4, Vec3, Vec4};
use lucerna_mesh::{Mesh, shapes};
use lucerna_raster::{RasterConfig, Rasterizer};
use lucerna_shading::{Encoding, Frame, Method, RenderOptions, Scene, render};
use lucerna_trace::{Shape, Surface, TraceImage, TraceOptions, Tracer, protocol};

/// One way of shading a frame: a name for the CSV and the legend, and the
/// render call (options arrive with size and supersampling already set).
#[derive(Clone, Copy)]
pub(crate) struct Variant {
    /// Lower-case name (`flat`, `gouraud`, `phong`, ...).
    pub name: &'static str,
    /// Renders one frame.
    pub render: fn(&Scene, &RenderOptions) -> Frame,
}

fn with_method(scene: &Scene, options: &RenderOptions, method: Method) -> Frame {
    render(scene, &RenderOptions { method, ..*options })
}

/// The variants on the chart: `flat` lights each face with the mean of its
/// vertex normals (the seed's rule, the renderer's default),
/// `flat-geometric` with its geometric normal (the accuracy notes' rule).
/// `phong-unnormalized` and `gouraud-affine` are the protocol's failure
/// variants (`lucerna_shading::Variant`); `adaptive` is
/// `Method::Adaptive` at its default tolerance of 1 code.
pub(crate) const VARIANTS: &[Variant] = &[
    Variant {
        name: "flat",
        render: |s, o| with_method(s, o, Method::Flat),
    },
    Variant {
        name: "flat-geometric",
        render: |s, o| {
            render(
                s,
                &RenderOptions {
                    method: Method::Flat,
                    flat_normal: lucerna_shading::FlatNormal::Geometric,
                    ..*o
                },
            )
        },
    },
    Variant {
        name: "gouraud",
        render: |s, o| with_method(s, o, Method::Gouraud),
    },
    Variant {
        name: "phong",
        render: |s, o| with_method(s, o, Method::Phong),
    },
    Variant {
        name: "adaptive",
        render: |s, o| with_method(s, o, Method::Adaptive),
    },
    Variant {
        name: "phong-unnormalized",
        render: |s, o| {
            lucerna_shading::render_variant(
                s,
                &RenderOptions {
                    method: Method::Phong,
                    ..*o
                },
                lucerna_shading::Variant::PhongUnnormalized,
            )
        },
    },
    Variant {
        name: "gouraud-affine",
        render: |s, o| {
            lucerna_shading::render_variant(
                s,
                &RenderOptions {
                    method: Method::Gouraud,
                    ..*o
                },
                lucerna_shading::Variant::AffineInterpolation,
            )
        },
    },
];

/// Image size and supersampling of the accuracy renders (truth and test
/// use the same sample points: the tracer's centred k × k pattern is the
/// rasterizer's `ssaa = k` pixel grid).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Protocol {
    /// Width and height in pixels.
    pub size: u32,
    /// Samples per pixel along each axis.
    pub samples_per_axis: u32,
}

impl Protocol {
    /// §2.1 of the accuracy notes: 256², 4 × 4 samples per pixel.
    pub const FULL: Protocol = Protocol {
        size: protocol::SIZE,
        samples_per_axis: protocol::SAMPLES_PER_AXIS,
    };
}

/// How frames are timed (timing-only renders, separate from accuracy).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Timing {
    /// Width and height in pixels (1 sample per pixel).
    pub size: u32,
    /// Timed frames per point (the fastest is the point's time, the median
    /// is recorded beside it), after one warm-up frame.
    pub frames: usize,
    /// Thread counts, each a local rayon pool.
    pub threads: Vec<usize>,
}

/// What a sweep covers.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Plan {
    /// Accuracy protocol.
    pub protocol: Protocol,
    /// Lat-long sphere resolutions N (N stacks, 2N slices).
    pub lat_long: Vec<u32>,
    /// Icosphere subdivision levels.
    pub icosphere: Vec<u32>,
    /// Include the model cases (torus mesh, taxi, teapot) against mesh truth.
    pub models: bool,
    /// Timing, if any.
    pub timing: Option<Timing>,
}

impl Plan {
    /// The full chart: every N and level of §6(2), both models, timing at
    /// 512² 1 spp with 1 and 2 threads.
    pub fn full() -> Plan {
        Plan {
            protocol: Protocol::FULL,
            lat_long: vec![4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 192],
            icosphere: (1..=6).collect(),
            models: true,
            timing: Some(Timing {
                size: 512,
                frames: 15,
                threads: vec![1, 2],
            }),
        }
    }

    /// A CI-sized sweep: fewer resolutions, same protocol.
    pub fn quick() -> Plan {
        Plan {
            lat_long: vec![4, 8, 16, 32, 64],
            icosphere: vec![1, 2, 3, 4],
            ..Plan::full()
        }
    }

    /// The meshes of this plan, in sweep order.
    pub fn cases(&self, root: &Path) -> Result<Vec<Case>, String> {
        let mut cases: Vec<Case> = self
            .lat_long
            .iter()
            .map(|&n| Case::lat_long(n))
            .chain(self.icosphere.iter().map(|&l| Case::icosphere(l)))
            .collect();
        if self.models {
            cases.push(Case::torus());
            cases.push(Case::taxi(root)?);
            cases.push(Case::teapot(root)?);
        }
        Ok(cases)
    }
}

/// What a case's truth is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Truth {
    /// The exact unit sphere.
    AnalyticSphere,
    /// The ray-cast truth of the same mesh (interpolated normals).
    SameMesh,
}

/// One mesh of the sweep, in world space, with its truth.
#[derive(Clone, Debug)]
pub(crate) struct Case {
    /// Family: `lat-long`, `icosphere` or `model`.
    pub family: &'static str,
    /// Name of the point (`lat-long-32`, `taxi`, ...).
    pub name: String,
    /// The family's parameter (N, level; 0 for models).
    pub param: u32,
    /// The mesh, world space, with vertex normals.
    pub mesh: Mesh,
    /// Its truth.
    pub truth: Truth,
}

/// Tilt of the model cases, so the view is not symmetric (about x, then y).
fn model_tilt() -> Mat4 {
    Mat4::from_rotation_y(0.5) * Mat4::from_rotation_x(1.0)
}

/// Turns the built-in sphere's poles (on y) onto the x axis. The notes
/// leave the orientation open; this one reproduces their §2.1 table to
/// the second digit (Gouraud 4.8 / 1.24 / 0.51 and flat with geometric
/// normals 7.3 / 3.3 / 1.53 at N = 16 / 32 / 64), while poles on y give
/// Gouraud 1.53 at N = 32: where the highlight falls on the grid matters.
fn poles_on_x() -> Mat4 {
    Mat4::from_rotation_z(std::f32::consts::FRAC_PI_2)
}

impl Case {
    /// Lat-long unit sphere, N stacks and 2N slices, exact normals:
    /// 4N(N−1) triangles, poles on the x axis (see [`poles_on_x`]).
    pub fn lat_long(n: u32) -> Case {
        Case {
            family: "lat-long",
            name: format!("lat-long-{n}"),
            param: n,
            mesh: shapes::uv_sphere(1.0, 2 * n, n).transformed(poles_on_x()),
            truth: Truth::AnalyticSphere,
        }
    }

    /// Unit icosphere at `level`, exact normals: 20·4^level triangles.
    pub fn icosphere(level: u32) -> Case {
        Case {
            family: "icosphere",
            name: format!("icosphere-{level}"),
            param: level,
            mesh: shapes::icosphere(1.0, level),
            truth: Truth::AnalyticSphere,
        }
    }

    /// A tilted torus (R 0.7, r 0.3, 48 × 24 segments, exact vertex
    /// normals) against the ray cast of the same mesh.
    pub fn torus() -> Case {
        Case {
            family: "model",
            name: "torus-48x24".to_owned(),
            param: 0,
            mesh: shapes::torus(0.7, 0.3, 48, 24).transformed(model_tilt()),
            truth: Truth::SameMesh,
        }
    }

    /// The Kenney taxi (a faceted real model, its own crease normals), fitted
    /// into the unit sphere and tilted, against the ray cast of the same
    /// mesh.
    pub fn taxi(root: &Path) -> Result<Case, String> {
        Case::model(root, "taxi", "assets/models/obj-kenney-taxi/taxi.obj")
    }

    /// The Utah teapot (a smooth real model, 15,704 triangles, normals
    /// generated by the loader), fitted and tilted like the taxi.
    pub fn teapot(root: &Path) -> Result<Case, String> {
        Case::model(
            root,
            "teapot",
            "assets/models/obj-utah-teapot-mcguire/teapot.obj",
        )
    }

    /// A model file (all its objects merged, their own or generated
    /// normals), fitted into the unit sphere and tilted, against the ray
    /// cast of the same mesh.
    fn model(root: &Path, name: &str, file: &str) -> Result<Case, String> {
        let path = root.join(file);
        let loaded = lucerna_scene::load(&path).map_err(|e| e.to_string())?;
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut indices = Vec::new();
        for object in &loaded.scene.objects {
            let mesh = object.mesh.transformed(object.world_from_object);
            let base = positions.len() as u32;
            let fallback;
            let object_normals = match mesh.normals() {
                Some(n) => n,
                None => {
                    fallback = mesh.vertex_normals(lucerna_mesh::Weighting::default());
                    &fallback
                }
            };
            normals.extend_from_slice(object_normals);
            positions.extend_from_slice(mesh.positions());
            indices.extend(mesh.indices().iter().map(|t| t.map(|i| i + base)));
        }
        let merged = Mesh::new(positions, indices)
            .and_then(|m| m.with_normals(normals))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let bounds = merged.bounds();
        let radius = (bounds.size().length() * 0.5).max(f32::MIN_POSITIVE);
        let fit = model_tilt()
            * Mat4::from_scale(Vec3::splat(1.0 / radius))
            * Mat4::from_translation(-bounds.center());
        Ok(Case {
            family: "model",
            name: name.to_owned(),
            param: 0,
            mesh: merged.transformed(fit),
            truth: Truth::SameMesh,
        })
    }

    /// The protocol scene around this mesh.
    pub fn scene(&self) -> Scene {
        protocol::mesh_scene(self.mesh.clone())
    }

    /// The truth image at `protocol`.
    pub fn truth_image(&self, protocol: Protocol) -> Result<TraceImage, String> {
        let tracer = match self.truth {
            Truth::AnalyticSphere => protocol::analytic_sphere(),
            Truth::SameMesh => {
                let surface = Surface::new(
                    Shape::Mesh(self.mesh.clone()),
                    protocol::material(),
                    Mat4::IDENTITY,
                )
                .map_err(|e| e.to_string())?;
                Tracer::new(vec![surface], vec![protocol::light()], protocol::camera())
            }
        };
        tracer
            .render(&trace_options(protocol))
            .map_err(|e| e.to_string())
    }

    /// Per pixel, whether the rasterizer covers all k × k sample points (its
    /// visibility buffer at the supersampled size).
    pub fn raster_coverage(&self, protocol: Protocol) -> Vec<bool> {
        let k = protocol.samples_per_axis;
        let big = protocol.size * k;
        let clip_from_world = protocol::camera().clip_from_world(1.0);
        let clip: Vec<Vec4> = self
            .mesh
            .positions()
            .iter()
            .map(|p| clip_from_world * p.extend(1.0))
            .collect();
        let visible = Rasterizer::new(RasterConfig::default()).visibility(
            &clip,
            self.mesh.indices(),
            big,
            big,
        );
        let size = protocol.size;
        let mut covered = vec![true; (size * size) as usize];
        for y in 0..big {
            for x in 0..big {
                if visible.get(x, y).is_none() {
                    covered[((y / k) * size + x / k) as usize] = false;
                }
            }
        }
        covered
    }
}

/// The tracer options of `protocol` (everything else as §2.1).
pub(crate) fn trace_options(protocol: Protocol) -> TraceOptions {
    TraceOptions {
        width: protocol.size,
        height: protocol.size,
        samples_per_axis: protocol.samples_per_axis,
        ..TraceOptions::default()
    }
}

/// The rasterizer options of `protocol` (everything else as §2.1: `r·v`,
/// one-sided, no culling, black, sRGB).
pub(crate) fn render_options(protocol: Protocol) -> RenderOptions {
    RenderOptions {
        width: protocol.size,
        height: protocol.size,
        ssaa: protocol.samples_per_axis,
        encoding: Encoding::Srgb,
        ..RenderOptions::default()
    }
}

/// The render options of a timed frame: `timing`'s size, 1 sample per
/// pixel, everything else the renderer's default.
fn timed_options(timing: &Timing) -> RenderOptions {
    RenderOptions {
        width: timing.size,
        height: timing.size,
        ssaa: 1,
        ..RenderOptions::default()
    }
}

/// One timed point: the fastest and the median of its frames (ms).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FrameTime {
    /// The fastest frame: the chart's time of the point.
    pub min: f64,
    /// The median frame: with `min`, the point's spread.
    pub median: f64,
    /// The last timed frame's [`Frame::adaptive_counts`] (the same in every
    /// frame: a decision does not depend on the thread count).
    ///
    /// [`Frame::adaptive_counts`]: lucerna_shading::Frame::adaptive_counts
    pub adaptive_counts: Option<[u64; 3]>,
}

impl FrameTime {
    /// The fastest and the median of `ms` (`None` when empty), with the
    /// frames' `adaptive_counts`.
    pub fn of(ms: &[f64], adaptive_counts: Option<[u64; 3]>) -> Option<FrameTime> {
        let mut sorted = ms.to_vec();
        sorted.sort_by(f64::total_cmp);
        Some(FrameTime {
            min: *sorted.first()?,
            median: sorted[sorted.len() / 2],
            adaptive_counts,
        })
    }
}

/// The frame times of every variant on `scene` (outer: variants in
/// order; inner: thread counts of `timing`), taken interleaved so that a
/// burst of load on this shared machine hits every method alike: per thread
/// count, in its own local rayon pool, one warm-up frame of each variant,
/// then `timing.frames` rounds of one frame of each variant, each round
/// starting one variant later than the one before.
pub(crate) fn time_case(
    scene: &Scene,
    variants: &[Variant],
    timing: &Timing,
) -> Result<Vec<Vec<FrameTime>>, String> {
    let options = timed_options(timing);
    let mut times = vec![Vec::with_capacity(timing.threads.len()); variants.len()];
    for &threads in &timing.threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| e.to_string())?;
        let samples = pool.install(|| {
            for variant in variants {
                std::hint::black_box((variant.render)(scene, &options));
            }
            let mut samples = vec![Vec::with_capacity(timing.frames); variants.len()];
            let mut counts = vec![None; variants.len()];
            for round in 0..timing.frames.max(1) {
                for k in 0..variants.len() {
                    let index = (k + round) % variants.len();
                    let start = Instant::now();
                    let frame = (variants[index].render)(scene, &options);
                    let elapsed = start.elapsed().as_secs_f64() * 1e3;
                    counts[index] = std::hint::black_box(frame).adaptive_counts;
                    samples[index].push(elapsed);
                }
            }
            (samples, counts)
        });
        let (samples, counts) = samples;
        for ((per_variant, ms), &counts) in times.iter_mut().zip(&samples).zip(&counts) {
            per_variant.push(FrameTime::of(ms, counts).ok_or("no frames timed")?);
        }
    }
    Ok(times)
}
