//! [`Method::Adaptive`]: per triangle the cheapest of flat, Gouraud and
//! Phong that stays within [`RenderOptions::tolerance_codes`] of Phong.
//!
//! One frame, in two steps:
//! 1. [`ReachingLights`]: a point or spot light whose diffuse and specular
//!    contribution cannot reach [`SKIP_SHARE`] of the tolerance anywhere in
//!    the scene's bounds is dropped (its ambient term is kept); everything
//!    below shades with the lights that remain.
//! 2. Every vertex lit once, four per `shade_x4` call
//!    ([`ShadeContext::lit_vertices`]: a pass over all vertices costs less
//!    than lighting the visible ones one at a time on first use).
//! 3. The draw, by one of three [`Route`]s chosen per frame from the
//!    triangles' mean projected size and, where that allows a split or a
//!    deferred draw, from a sampled estimate of what it would save
//!    ([`FrameEstimate`]: one triangle in [`ESTIMATE_STRIDE`], the share
//!    of the front-facing area decided flat or Gouraud and the size of the
//!    triangles lit per pixel; a frame that would not gain is drawn by
//!    Phong's own resolve): every pixel takes its triangle's
//!    flat colour (the mean of its vertex colours), its interpolated vertex
//!    colours or per-pixel lighting, the same pixels by every route.
//!    - [`Route::Deferred`]: a visibility pass, then the first visible
//!      pixel of a triangle decides it ([`ShadeContext::decide`]; the
//!      decision is one byte per triangle), so back-facing, off-screen and
//!      hidden triangles are never decided.
//!    - [`Route::Split`] (larger triangles, one-sided): the front-facing
//!      on-screen triangles decided first, the flat ones drawn forward at
//!      flat's price, then the others forward, each fragment shaded by its
//!      triangle's decision, with no visibility pass and no resolve.
//!    - [`Route::AllPhong`] (tiny triangles, or too little to save):
//!      Phong's own resolve.
//!
//!    A decision is a pure function of the triangle, so the frame is
//!    bit-identical for any thread count.
//!
//! A decision first tries the vertex rule ([`gouraud_error_bound`]: a
//! Taylor bound on |Phong − Gouraud| from the vertex data alone, no lighting
//! between the vertices; first with each segment's worst case, then, where
//! that is too loose, with the enclosing radii of the vertices and normals,
//! about five times tighter), which settles the small, smooth triangles of a
//! fine mesh cheaply; where it does not apply or is too loose, the seven
//! samples decide (vertices, edge midpoints, centroid, and the specular
//! lobe against the normals' spread). The rule covers every kind of light:
//! directional, point, spot (inside, outside or across a smooth cone edge;
//! a hard edge crossing the triangle falls back to the samples) and lights
//! with a range (a triangle wholly inside or beyond it; one the range's
//! end crosses falls back).
//!
//! Pixels of a decided triangle are written four lanes per encode; a run
//! of eight lanes on one triangle is decided once.
//!
//! The samples' edge midpoints are not shared between the two triangles of
//! an edge: the three midpoints and the centroid are one [`shade_x4`](lucerna_reflection::shade_x4) call,
//! which costs the same with one live lane as with four, so sharing would
//! save no lighting, and it would need an edge table (a per-mesh
//! adjacency, built and stored per frame or per scene) to find the shared
//! cell. (The sample path decides 70 % of the decided triangles of the
//! lat-long sphere at 512² at N = 32, 7 % at N = 96 and 4 % at N = 192.)
//!
//! [`Method::Adaptive`]: crate::Method::Adaptive
//! [`RenderOptions::tolerance_codes`]: crate::RenderOptions::tolerance_codes

use std::sync::LazyLock;
use std::sync::atomic::{AtomicU8, Ordering};
use std::time::Instant;

use glam::{Vec3, Vec4};
use lucerna_raster::{
    Buffer2d, ClipVertex, Fragment, FragmentRow, FragmentShader, FrontFace, ROW_LANES, Rasterizer,
    Resolve, Visible, VisibleRow,
};
use lucerna_reflection::{Attenuation, Light, LightKind, Material, Specular, Vec3x4};
use rayon::prelude::*;

use crate::render::{PhongResolve, PixelSink, ShadeContext, gouraud_x4, ms_since};
use crate::{Encoding, StageTimings};

/// The share of [`RenderOptions::tolerance_codes`] the seven samples of a
/// triangle may use: the rest covers the error between the samples and the
/// rounding to whole codes (a continuous error below 1 code can round to
/// 1, never to 2). Set by measurement (`adaptive_budget_sweep` in the
/// tests, 39 scenes, tolerances 1 and 2 codes): the worst pixel first
/// exceeds the tolerance at 0.7 (tolerance 2, with a lobe fraction of 1) and
/// at 0.8 (tolerance 1); 0.6 keeps one step of margin and gives Phong 10 %
/// fewer triangles than the earlier hand-set 0.5.
///
/// [`RenderOptions::tolerance_codes`]: crate::RenderOptions::tolerance_codes
pub(crate) const SAMPLED_SHARE: f32 = 0.6;

/// The largest normal spread, as a share of the specular lobe's half width
/// in normal angle, that the seven samples still resolve. Set by the same
/// sweep: it matters little (Phong triangles fall 3 % from 0.25 to 2);
/// 0.5 keeps one step of margin in both parameters at once (share 0.7 with
/// fraction 0.75 still holds, share 0.7 with fraction 1 fails at tolerance 2).
pub(crate) const LOBE_FRACTION: f32 = 0.5;

/// The two hand-free parameters of the decision: [`SAMPLED_SHARE`] and
/// [`LOBE_FRACTION`], as one value so that the tests can sweep them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Tuning {
    /// Share of the tolerance the samples may use.
    pub(crate) sampled_share: f32,
    /// Resolved normal spread, as a share of the lobe's half width.
    pub(crate) lobe_fraction: f32,
}

impl Tuning {
    /// The constants.
    pub(crate) const DEFAULT: Tuning = Tuning {
        sampled_share: SAMPLED_SHARE,
        lobe_fraction: LOBE_FRACTION,
    };
}

/// The tuning the test build's `adaptive_budget_sweep` sets (only that
/// ignored test changes it; every other test sees [`Tuning::DEFAULT`]).
#[cfg(test)]
pub(crate) static TUNING: std::sync::Mutex<Tuning> = std::sync::Mutex::new(Tuning::DEFAULT);

/// The tuning in force: the constants outside the tests.
fn tuning() -> Tuning {
    #[cfg(test)]
    {
        *TUNING
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
    #[cfg(not(test))]
    {
        Tuning::DEFAULT
    }
}

/// The share of the tolerance that dropped lights may take (out of the
/// samples' [`SAMPLED_SHARE`], so the bound holds with and without them).
pub(crate) const SKIP_SHARE: f32 = 0.125;

/// Triangles whose projection covers fewer target pixels than this are
/// lit per pixel without a decision: a decision (about 900 instructions
/// by the vertex rule, more by the samples) costs more than Phong's
/// lighting of their few pixels (about 100 instructions a pixel in eight
/// lanes), and Phong is within any tolerance of itself. Set by measurement
/// (the chart's lat-long spheres and the teapot at 512², instruction
/// counts; see the crate README).
const SMALL_TRIANGLE_PIXELS: f32 = 16.0;

/// The whole-frame short cut: when the mesh has so many triangles for the
/// target that they average fewer than [`SMALL_TRIANGLE_PIXELS`] / 2 target
/// pixels each (half of them facing away), nearly every triangle would be
/// lit per pixel without a decision anyway, so the frame is drawn by
/// Phong's own resolve ([`AllPhong`]: no vertex pass, no decisions, no
/// per-row decision reads). Phong is within any tolerance of itself.
#[inline]
fn all_small(triangles: usize, target_pixels: usize) -> bool {
    triangles as f32 * SMALL_TRIANGLE_PIXELS >= 2.0 * target_pixels as f32
}

/// Phong's resolve for [`all_small`] frames, marking each front-facing
/// triangle it sees as decided Phong (so `Frame::adaptive_counts` still
/// counts the triangles with a visible sample).
struct AllPhong<'a, 'g, 'x, S> {
    phong: PhongResolve<'a, 'g, 'x, S>,
    decisions: &'a [AtomicU8],
}

impl<S: PixelSink> AllPhong<'_, '_, '_, S> {
    /// Marks `triangle` decided Phong unless `back` (a back face of a
    /// two-sided draw, which adaptive never decides).
    #[inline(always)]
    fn mark(&self, triangle: u32, back: bool) {
        let cell = &self.decisions[triangle as usize];
        if !back && cell.load(Ordering::Relaxed) == UNDECIDED {
            cell.store(Decision::Phong.code(), Ordering::Relaxed);
        }
    }
}

impl<S: PixelSink> Resolve<S::Pixel> for AllPhong<'_, '_, '_, S> {
    #[inline(always)]
    fn resolve(&self, x: u32, y: u32, visible: &Visible) -> S::Pixel {
        let two_sided = self.phong.context.two_sided;
        self.mark(visible.triangle, two_sided && !visible.front_facing);
        self.phong.resolve(x, y, visible)
    }

    #[inline(always)]
    fn resolve_x4(&self, x: u32, y: u32, visible: &[Option<Visible>; 4], out: &mut [S::Pixel]) {
        let two_sided = self.phong.context.two_sided;
        for v in visible.iter().flatten() {
            self.mark(v.triangle, two_sided && !v.front_facing);
        }
        self.phong.resolve_x4(x, y, visible, out);
    }

    #[inline(always)]
    fn resolve_row(&self, x: u32, y: u32, row: &VisibleRow, out: &mut [S::Pixel]) {
        let two_sided = self.phong.context.two_sided;
        if row.mask != 0 && !two_sided {
            // Every lane holds a covered lane's triangle (uncovered lanes
            // copy one), so marking each lane's triangle where it changes
            // marks exactly the covered ones, with no mask test per lane.
            self.mark(row.triangle[0], false);
            if !row.one_triangle {
                for k in 1..ROW_LANES {
                    if row.triangle[k] != row.triangle[k - 1] {
                        self.mark(row.triangle[k], false);
                    }
                }
            }
        } else if row.mask != 0 {
            // Back faces are not marked: once per run of covered lanes on
            // one triangle (one facing).
            let mut previous = None;
            for k in 0..ROW_LANES {
                let triangle = row.triangle[k];
                if row.mask & (1 << k) != 0 && previous != Some(triangle) {
                    previous = Some(triangle);
                    self.mark(triangle, row.front_facing & (1 << k) == 0);
                }
            }
        }
        self.phong.resolve_row(x, y, row, out);
    }
}

/// The area in target pixels of a triangle with clip positions `clip`
/// (`half_size`: half the target's size); infinite where a vertex is not in
/// front of the eye (w ≤ 0: the projection is unbounded), so such
/// triangles are always decided.
#[inline(always)]
fn projected_pixels(clip: [Vec4; 3], half_size: glam::Vec2) -> f32 {
    if clip.iter().any(|c| c.w <= 0.0) {
        return f32::INFINITY;
    }
    let [p, q, r] = clip.map(|c| glam::Vec2::new(c.x, c.y) / c.w * half_size);
    0.5 * (q - p).perp_dot(r - p).abs()
}

/// Triangles per parallel work item when the decision cells are made.
const TRIANGLE_CHUNK: usize = 4096;

/// Buckets of the code-slope table over linear levels [0, 1].
const SLOPE_STEPS: usize = 1024;

/// Codes per unit of linear light of the 8-bit sRGB curve at the start of
/// each of [`SLOPE_STEPS`] buckets: the curve's slope only falls with the
/// level, so a bucket's entry bounds the slope anywhere inside it.
static SRGB_SLOPE: LazyLock<Vec<f32>> = LazyLock::new(|| {
    (0..SLOPE_STEPS)
        .map(|i| {
            let level = i as f64 / SLOPE_STEPS as f64;
            // The linear segment is steeper (12.92) than the power segment
            // at its start (12.70): the curve is not C¹ there.
            let slope = if level < 0.003_130_8 {
                12.92
            } else {
                1.055 / 2.4 * level.powf(1.0 / 2.4 - 1.0)
            };
            (255.0 * slope) as f32
        })
        .collect()
});

/// Codes per unit of linear light of `encoding` at every level at or above
/// `level` (an upper bound; `level` clamped to [0, 1]).
#[inline]
fn code_slope(encoding: Encoding, level: f32) -> f32 {
    match encoding {
        Encoding::Linear => 255.0,
        Encoding::Srgb => {
            // `as` saturates: NaN and negatives to 0, > 1 to the last bucket.
            let bucket = ((level * SLOPE_STEPS as f32) as usize).min(SLOPE_STEPS - 1);
            SRGB_SLOPE[bucket]
        }
    }
}

/// [`code_slope`] per channel.
#[inline]
fn code_slope3(encoding: Encoding, level: Vec3) -> Vec3 {
    Vec3::new(
        code_slope(encoding, level.x),
        code_slope(encoding, level.y),
        code_slope(encoding, level.z),
    )
}

/// The lights [`Method::Adaptive`] shades with: the scene's lights less those
/// whose diffuse and specular contribution, bounded over the scene
/// (attenuation at the nearest possible distance, the spot cone against the
/// bounds' sphere, `kd·Ld + ks·Ls` of the brightest material), stays below
/// [`SKIP_SHARE`] of the tolerance together, at the steepest slope of the
/// encoding the scene can reach (its darkest possible level: emission plus
/// ambient). The dropped lights' ambient terms stay, summed into one
/// ambient-only light.
///
/// [`Method::Adaptive`]: crate::Method::Adaptive
#[derive(Clone, Debug)]
pub(crate) struct ReachingLights {
    /// The lights to shade with.
    pub(crate) lights: Vec<Light>,
    /// How many of the scene's lights were dropped (the tests read it).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) skipped: usize,
    /// Upper bound, per channel in linear light, of what the dropped lights
    /// would have added anywhere in the scene.
    pub(crate) skipped_linear: f32,
}

impl ReachingLights {
    /// Splits `lights` for `materials` inside `bounds` (min, max; `None`:
    /// no geometry, nothing dropped) at `tolerance_codes` of `encoding`.
    pub(crate) fn new(
        lights: &[Light],
        materials: &[Material],
        bounds: Option<(Vec3, Vec3)>,
        encoding: Encoding,
        tolerance_codes: f32,
    ) -> ReachingLights {
        let keep_all = ReachingLights {
            lights: lights.to_vec(),
            skipped: 0,
            skipped_linear: 0.0,
        };
        let Some((min, max)) = bounds else {
            return keep_all;
        };
        // The darkest level any lit point can have: emission plus ambient.
        let ambient: Vec3 = lights.iter().map(Light::ambient).sum();
        let darkest = materials
            .iter()
            .map(|m| (m.emission() + m.ka() * ambient).min_element())
            .fold(f32::INFINITY, f32::min);
        let budget = SKIP_SHARE * tolerance_codes / code_slope(encoding, darkest);
        let mut kept = Vec::with_capacity(lights.len());
        let mut skipped = 0;
        let mut skipped_linear = 0.0f32;
        let mut skipped_ambient = Vec3::ZERO;
        for light in lights {
            let reach = light_reach(light, materials, min, max);
            if skipped_linear + reach <= budget {
                skipped += 1;
                skipped_linear += reach;
                skipped_ambient += light.ambient();
            } else {
                kept.push(*light);
            }
        }
        if skipped == 0 {
            return keep_all;
        }
        if skipped_ambient != Vec3::ZERO {
            let ambient_only = Light::new(
                LightKind::Directional {
                    direction: Vec3::NEG_Z,
                },
                skipped_ambient,
                Vec3::ZERO,
                Vec3::ZERO,
            );
            match ambient_only {
                Ok(light) => kept.push(light),
                Err(_) => return keep_all,
            }
            // Summing the ambient terms in another order moves the last bits.
            skipped_linear += 1e-6;
        }
        ReachingLights {
            lights: kept,
            skipped,
            skipped_linear,
        }
    }
}

/// The most a light's diffuse plus specular term can add to one channel of
/// any point in the box `min`..`max`, for the brightest of `materials`.
fn light_reach(light: &Light, materials: &[Material], min: Vec3, max: Vec3) -> f32 {
    let brightest = materials
        .iter()
        .map(|m| (m.kd() * light.diffuse() + m.ks() * light.specular()).max_element())
        .fold(0.0f32, f32::max);
    let factor = match *light.kind() {
        LightKind::Directional { .. } => 1.0,
        LightKind::Point {
            position,
            attenuation,
        } => attenuation.factor(position.distance(position.clamp(min, max))),
        LightKind::Spot {
            position,
            direction,
            attenuation,
            outer_angle,
            ..
        } => {
            // The cone misses the box when it misses the box's sphere.
            let (centre, radius) = ((min + max) * 0.5, (max - min).length() * 0.5);
            let to_centre = centre - position;
            let distance = to_centre.length();
            let misses = distance > radius && {
                let axis_angle = (to_centre.dot(direction) / distance)
                    .clamp(-1.0, 1.0)
                    .acos();
                axis_angle - (radius / distance).asin() > outer_angle
            };
            if misses {
                0.0
            } else {
                attenuation.factor(position.distance(position.clamp(min, max)))
            }
        }
    };
    (brightest * factor).min(f32::MAX)
}

/// A material's specular lobe, as the decisions need it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lobe {
    /// Whether the material has any specular (`ks` not zero).
    has_specular: bool,
    /// The exponent α (at least 1e-3).
    alpha: f32,
    /// The cosine of [`LOBE_FRACTION`] of the lobe's half width in normal
    /// angle: a triangle whose normals all lie closer than that to their
    /// mean resolves the highlight.
    cos_resolved: f32,
    /// How fast the specular cosine's angle grows with the normal's angle
    /// to the half vector (2 for `r·v`, 1 for `n·h`).
    rate: f32,
}

impl Lobe {
    pub(crate) fn new(material: &Material, specular: Specular, lobe_fraction: f32) -> Lobe {
        let alpha = material.shininess().max(1e-3);
        // Half width of the lobe at half height, in the lobe's own angle.
        let lobe = 0.5f32.powf(1.0 / alpha).clamp(-1.0, 1.0).acos();
        // The specular peaks where n = h for both r·v and n·h; r·v falls
        // twice as fast with the normal's angle to h.
        let (normal_lobe, rate) = match specular {
            Specular::Reflect => (0.5 * lobe, 2.0),
            Specular::Halfway => (lobe, 1.0),
        };
        Lobe {
            has_specular: material.has_specular(),
            alpha,
            cos_resolved: (lobe_fraction * normal_lobe).cos(),
            rate,
        }
    }
}

/// [`ShadeContext::estimate`] samples one triangle in this many.
const ESTIMATE_STRIDE: usize = 8;

/// A frame that the triangle size sends to [`Route::Split`] is split when
/// at least this share of its sampled front-facing area is decided flat or
/// Gouraud, or when its per-pixel-lit triangles are large
/// ([`LARGE_PHONG_PIXELS`]); otherwise it is drawn by Phong's own resolve
/// ([`Route::AllPhong`]). Set by measurement (cachegrind instructions per
/// frame at the chart's 512², one thread, each route against Phong): the
/// taxi (share 0.34: 37.5 against Phong's 37.7 M; deferred 36.8) and the
/// lat-long spheres N = 24 … 48 (0.87–0.89; N = 32: 78.1 against 92.3 M)
/// gain by splitting; the chart's torus (0.19, its per-pixel triangles
/// about 114 pixels, concave: overdrawn front faces are shaded) loses 18 %
/// split (82.1 against 69.6 M) and 8 % deferred (75.3), so no route of its
/// frame beats Phong (session 8 counts).
const SPLIT_MIN_SAVED_SHARE: f64 = 0.3;

/// See [`SPLIT_MIN_SAVED_SHARE`]: per-pixel-lit triangles of at least this
/// many target pixels on average are drawn forward at about Phong's price
/// (few partial rows, no per-fragment path), so a split frame of them
/// still gains from its flat ones (lat-long N = 8, 12, 16: shares 0.17 to
/// 0.23, 7, 4 and 3 % fewer instructions than Phong).
const LARGE_PHONG_PIXELS: f64 = 256.0;

/// A frame that the triangle size sends to [`Route::Deferred`] is drawn
/// deferred when at least this share of its sampled front-facing area is
/// decided flat or Gouraud, else by Phong's own resolve: the per-row
/// decision reads, the vertex pass and the decisions cost about what the
/// saved lighting gives back (session 8, the chart's 512² frames, one
/// thread, M instructions, deferred / Phong's resolve route / Phong:
/// lat-long N = 64, share 0.88: 118.9 / 121.6 / 119.0; icosphere level 5,
/// 0.83: 127.3 / 126.6 / 124.5; the teapot, 0.52, mostly small triangles:
/// 57.5 / 52.3 / 51.9).
const DEFERRED_MIN_SAVED_SHARE: f64 = 0.6;

/// A frame's sampled shares ([`ShadeContext::estimate`]), for the route.
#[derive(Clone, Debug)]
struct FrameEstimate {
    /// Projected target pixels of the sampled front-facing on-screen
    /// triangles, by what lights them: flat, Gouraud, per pixel (decided
    /// Phong, or too small to decide).
    area: [f64; 3],
    /// How many sampled triangles were lit per pixel.
    phong_triangles: u32,
    /// The sampled triangles that were decided, with their decisions.
    decided: Vec<(u32, Decision)>,
}

impl FrameEstimate {
    /// The share of the sampled area decided flat or Gouraud (0 when
    /// nothing was sampled).
    fn saved_share(&self) -> f64 {
        let total: f64 = self.area.iter().sum();
        if total > 0.0 {
            (self.area[0] + self.area[1]) / total
        } else {
            0.0
        }
    }

    /// The mean projected area of the sampled triangles lit per pixel
    /// (infinite when there are none).
    fn mean_phong_pixels(&self) -> f64 {
        if self.phong_triangles == 0 {
            f64::INFINITY
        } else {
            self.area[Decision::Phong as usize] / f64::from(self.phong_triangles)
        }
    }

    /// The route for a frame whose triangle size gives `by_size` (not
    /// [`Route::AllPhong`]): `by_size` where it saves enough
    /// ([`SPLIT_MIN_SAVED_SHARE`], [`LARGE_PHONG_PIXELS`],
    /// [`DEFERRED_MIN_SAVED_SHARE`]), else Phong's own resolve.
    fn route(&self, by_size: Route) -> Route {
        #[cfg(test)]
        if FORCED_ROUTE.with(std::cell::Cell::get).is_some() {
            return by_size;
        }
        let share = self.saved_share();
        let pays = match by_size {
            Route::Split => {
                share >= SPLIT_MIN_SAVED_SHARE || self.mean_phong_pixels() >= LARGE_PHONG_PIXELS
            }
            Route::Deferred => share >= DEFERRED_MIN_SAVED_SHARE,
            Route::AllPhong => true,
        };
        if pays { by_size } else { Route::AllPhong }
    }
}

/// What every decision of one frame shares.
struct FrameBudget<'v> {
    /// The lit vertices (front side, reaching lights, clamped): Gouraud's
    /// vertex colours bit for bit, every vertex lit once, before the draw
    /// ([`ShadeContext::lit_vertices`]).
    vertex_colors: &'v [Vec3],
    /// Per material of the geometry.
    lobes: Vec<Lobe>,
    /// [`SAMPLED_SHARE`] of the tolerance, in codes.
    sampled_codes: f32,
    /// [`ReachingLights::skipped_linear`].
    skipped_linear: f32,
    /// Half the target's width and height in pixels (NDC to pixels).
    half_size: glam::Vec2,
}

impl ShadeContext<'_, '_> {
    /// The adaptive draw call (see the module documentation).
    pub(crate) fn draw_adaptive<S: PixelSink>(
        &self,
        rasterizer: &Rasterizer,
        sink: &S,
        clear: S::Pixel,
        target: &mut Buffer2d<S::Pixel>,
        timings: &mut StageTimings,
        adaptive_counts: &mut Option<[u64; 3]>,
    ) {
        let g = self.geometry;
        let start = Instant::now();
        let reaching = self.reaching_lights();
        let context = ShadeContext {
            geometry: g,
            lights: &reaching.lights,
            specular: self.specular,
            eye: self.eye,
            two_sided: self.two_sided,
            flat_normal: self.flat_normal,
            normals: self.normals,
            tolerance_codes: self.tolerance_codes,
            encoding: self.encoding,
        };
        let pixels = target.width() as usize * target.height() as usize;
        let tuning = tuning();
        let lobes: Vec<Lobe> = g
            .materials
            .iter()
            .map(|m| Lobe::new(m, self.specular, tuning.lobe_fraction))
            .collect();
        let budget_with = |vertex_colors| FrameBudget {
            vertex_colors,
            lobes: lobes.clone(),
            sampled_codes: tuning.sampled_share * self.tolerance_codes,
            skipped_linear: reaching.skipped_linear,
            half_size: glam::Vec2::new(target.width() as f32, target.height() as f32) * 0.5,
        };
        // One byte per triangle (a zeroed allocation: `UNDECIDED` is 0).
        let decisions: Vec<AtomicU8> = (0..g.triangles.len())
            .map(|_| AtomicU8::new(UNDECIDED))
            .collect();
        let by_size = Route::of_frame(g.triangles.len(), pixels, self.two_sided);
        let (route, sampled) = if by_size == Route::AllPhong {
            (Route::AllPhong, Vec::new())
        } else {
            let counter_clockwise = rasterizer.config().front_face == FrontFace::CounterClockwise;
            let estimate = context.estimate(&budget_with(&[]), counter_clockwise);
            (estimate.route(by_size), estimate.decided)
        };
        // The whole-frame short cut lights no vertex.
        let vertex_colors = if route == Route::AllPhong {
            Vec::new()
        } else {
            // The estimate's decisions are the frame's (a decision is a pure
            // function of the triangle): kept, not made twice, where the
            // route counts the triangles it shades (the split; the deferred
            // route counts those it decides, and a sampled triangle may be
            // hidden).
            let sampled = if route == Route::Split {
                sampled
            } else {
                Vec::new()
            };
            #[cfg(test)]
            let sampled = if KEEP_ESTIMATE.with(std::cell::Cell::get) {
                sampled
            } else {
                Vec::new()
            };
            for &(t, decision) in &sampled {
                decisions[t as usize].store(decision.code(), Ordering::Relaxed);
            }
            context.lit_vertices()
        };
        let budget = budget_with(&vertex_colors);
        timings.shade_ms += ms_since(start);
        let start = Instant::now();
        let phong = PhongResolve {
            context: &context,
            sink,
        };
        let resolve = AdaptiveResolve {
            context: &context,
            sink,
            decisions: &decisions,
            budget: &budget,
        };
        // The split route decides before the draw: it counts the triangles
        // it shades (the others count those they decide, on first sight).
        let shown = match route {
            Route::AllPhong => {
                let resolve = AllPhong {
                    phong,
                    decisions: &decisions,
                };
                rasterizer.draw_deferred_x4(&g.clip, &g.triangles, &resolve, clear, target);
                None
            }
            Route::Deferred => {
                rasterizer.draw_deferred_x4(&g.clip, &g.triangles, &resolve, clear, target);
                None
            }
            Route::Split => Some(resolve.draw_split(rasterizer, clear, target)),
        };
        let mut counts = [0u64; 3];
        for (t, decision) in decisions.iter().enumerate() {
            let counted = shown
                .as_ref()
                .is_none_or(|shown| shown[t].load(Ordering::Relaxed) != 0);
            if let Some(decided) = Decision::from_code(decision.load(Ordering::Relaxed))
                && counted
            {
                counts[decided as usize] += 1;
            }
        }
        *adaptive_counts = Some(counts);
        timings.raster_ms += ms_since(start);
    }

    /// [`FrameEstimate`] of this frame: every [`ESTIMATE_STRIDE`]-th
    /// triangle, if it faces the viewer (`counter_clockwise`: the
    /// rasterizer's front face) and is on screen, by its projected area in
    /// target pixels (at most the target's) and its decision (made here,
    /// with its vertices lit by [`lit`](Self::lit), Gouraud's colours bit
    /// for bit; a triangle too small to decide counts as lit per pixel).
    /// Sequential and in triangle order, so the estimate, and the route it
    /// picks, do not depend on the thread count.
    fn estimate(&self, budget: &FrameBudget<'_>, counter_clockwise: bool) -> FrameEstimate {
        let g = self.geometry;
        let target_pixels = 4.0 * budget.half_size.x * budget.half_size.y;
        let mut estimate = FrameEstimate {
            area: [0.0; 3],
            phong_triangles: 0,
            decided: Vec::new(),
        };
        for t in (0..g.triangles.len()).step_by(ESTIMATE_STRIDE) {
            let triangle = g.triangles[t];
            let clip = triangle.map(|i| g.clip[i as usize]);
            if !front_on_screen(clip, counter_clockwise) {
                continue;
            }
            let area = projected_pixels(clip, budget.half_size).min(target_pixels);
            let decision = if area < SMALL_TRIANGLE_PIXELS {
                Decision::Phong
            } else {
                let material = g.material_of_triangle(t as u32);
                #[cfg(test)]
                let flip = if BROKEN_ESTIMATE.with(std::cell::Cell::get) {
                    -1.0
                } else {
                    1.0
                };
                #[cfg(not(test))]
                let flip = 1.0;
                let vertex = triangle.map(|i| {
                    let i = i as usize;
                    self.lit(material, g.world_position[i], flip * g.world_normal[i])
                });
                let decision = self.decide_with(t as u32, budget, vertex);
                estimate.decided.push((t as u32, decision));
                decision
            };
            estimate.area[decision as usize] += f64::from(area);
            estimate.phong_triangles += u32::from(decision == Decision::Phong);
        }
        estimate
    }

    /// Every vertex lit once with its object's material (front side,
    /// clamped): [`lit`](Self::lit) bit for bit, four vertices per
    /// [`lit_x4`](Self::lit_x4) call where they share a material, in
    /// parallel groups of four (so the values do not depend on the thread
    /// count). A pass over all vertices, hidden ones included, costs less
    /// than lighting the visible ones one at a time on first use (and the
    /// resolve then reads plain colours).
    pub(crate) fn lit_vertices(&self) -> Vec<Vec3> {
        let g = self.geometry;
        let count = g.world_position.len();
        // A vertex's material is its triangles' (one object's); vertices
        // of no triangle are never read.
        let per_vertex: Option<Vec<u32>> = (g.materials.len() > 1).then(|| {
            let mut index = vec![0u32; count];
            for (t, triangle) in g.triangles.iter().enumerate() {
                let m = material_index(&g.materials, g.material_of_triangle(t as u32)) as u32;
                for &v in triangle {
                    index[v as usize] = m;
                }
            }
            index
        });
        let material_of = |v: usize| per_vertex.as_ref().map_or(0, |index| index[v] as usize);
        let groups: Vec<[Vec3; 4]> = (0..count.div_ceil(4))
            .into_par_iter()
            .with_min_len(TRIANGLE_CHUNK / 4)
            .map(|group| {
                let first = group * 4;
                // Lanes past the end repeat the last vertex (discarded).
                let lane = |k: usize| (first + k).min(count - 1);
                let lanes = [lane(0), lane(1), lane(2), lane(3)];
                let material = material_of(lanes[0]);
                if lanes.iter().all(|&v| material_of(v) == material) {
                    self.lit_x4(
                        &g.materials[material],
                        lanes.map(|v| g.world_position[v]),
                        lanes.map(|v| g.world_normal[v]),
                    )
                } else {
                    lanes.map(|v| {
                        self.lit(
                            &g.materials[material_of(v)],
                            g.world_position[v],
                            g.world_normal[v],
                        )
                    })
                }
            })
            .collect();
        let mut colors = groups.into_flattened();
        colors.truncate(count);
        colors
    }

    /// This frame's [`ReachingLights`] (the bounds of every vertex).
    pub(crate) fn reaching_lights(&self) -> ReachingLights {
        let g = self.geometry;
        let attenuated = self
            .lights
            .iter()
            .any(|l| !matches!(l.kind(), LightKind::Directional { .. }));
        let bounds = if attenuated && !g.world_position.is_empty() {
            Some(
                g.world_position
                    .par_iter()
                    .with_min_len(TRIANGLE_CHUNK)
                    .fold(
                        || (Vec3::INFINITY, Vec3::NEG_INFINITY),
                        |(lo, hi), &p| (lo.min(p), hi.max(p)),
                    )
                    .reduce(
                        || (Vec3::INFINITY, Vec3::NEG_INFINITY),
                        |(a, b), (c, d)| (a.min(c), b.max(d)),
                    ),
            )
        } else if g.world_position.is_empty() {
            None
        } else {
            // Directional lights only: the bounds do not matter.
            Some((Vec3::ZERO, Vec3::ZERO))
        };
        ReachingLights::new(
            self.lights,
            &g.materials,
            bounds,
            self.encoding,
            self.tolerance_codes,
        )
    }

    /// [`Method::Adaptive`]'s choice for one triangle (front side): flat if
    /// its seven samples (vertices, edge midpoints, centroid, each lit with
    /// the normal Phong would use there) encode within the budget of each
    /// other, else Gouraud if the interpolated vertex colours predict the
    /// midpoints and centroid within the budget, else Phong; flat and
    /// Gouraud only where no specular highlight can hide between the
    /// samples ([`ShadeContext::highlight_resolved`]). The budget is
    /// [`SAMPLED_SHARE`] of the tolerance less what dropped lights may add.
    ///
    /// [`Method::Adaptive`]: crate::Method::Adaptive
    fn decide(&self, triangle: u32, budget: &FrameBudget<'_>) -> Decision {
        let [a, b, c] = self.geometry.triangles[triangle as usize].map(|i| i as usize);
        let colors = budget.vertex_colors;
        self.decide_with(triangle, budget, [colors[a], colors[b], colors[c]])
    }

    /// [`decide`](Self::decide) with the triangle's lit vertex colours
    /// `vertex` given (Gouraud's, bit for bit).
    fn decide_with(&self, triangle: u32, budget: &FrameBudget<'_>, vertex: [Vec3; 3]) -> Decision {
        /// Barycentric weights of the edge midpoints and the centroid.
        const INTERIOR: [Vec3; 4] = [
            Vec3::new(0.5, 0.5, 0.0),
            Vec3::new(0.0, 0.5, 0.5),
            Vec3::new(0.5, 0.0, 0.5),
            Vec3::splat(1.0 / 3.0),
        ];
        let g = self.geometry;
        let [a, b, c] = g.triangles[triangle as usize].map(|i| i as usize);
        if projected_pixels([g.clip[a], g.clip[b], g.clip[c]], budget.half_size)
            < SMALL_TRIANGLE_PIXELS
        {
            // Lighting its few pixels costs less than deciding.
            return Decision::Phong;
        }
        let material = g.material_of_triangle(triangle);
        let position = [
            g.world_position[a],
            g.world_position[b],
            g.world_position[c],
        ];
        let normal = [g.world_normal[a], g.world_normal[b], g.world_normal[c]];
        let lobe = budget.lobes[material_index(g.materials.as_slice(), material)];
        if let Some(decision) =
            self.decide_from_vertices(material, &lobe, position, normal, vertex, budget)
        {
            return decision;
        }
        let blend = |v: [Vec3; 3], w: Vec3| v[0] * w.x + v[1] * w.y + v[2] * w.z;
        let phong = self.lit_x4(
            material,
            INTERIOR.map(|w| blend(position, w)),
            INTERIOR.map(|w| blend(normal, w).normalize_or_zero()),
        );
        let mut low = vertex[0].min(vertex[1]).min(vertex[2]);
        let mut high = vertex[0].max(vertex[1]).max(vertex[2]);
        let mut gouraud_gap = Vec3::ZERO;
        for (sample, w) in phong.iter().zip(INTERIOR) {
            let predicted = blend(vertex, w);
            gouraud_gap = gouraud_gap.max((predicted - *sample).abs());
            low = low.min(*sample).min(predicted);
            high = high.max(*sample);
        }
        // Code differences from linear ones: by the mean value theorem a
        // linear gap between two values at or above `low` is at most the gap
        // times the encoding's slope at `low` (the slope only falls).
        let slope = code_slope3(self.encoding, low);
        let within = |gap: Vec3| {
            ((gap + Vec3::splat(budget.skipped_linear)) * slope).max_element()
                <= budget.sampled_codes
        };
        let candidate = if within(high - low) {
            Decision::Flat
        } else if within(gouraud_gap) {
            Decision::Gouraud
        } else {
            return Decision::Phong;
        };
        if self.highlight_resolved(&lobe, material, position, normal, low.min_element(), budget) {
            candidate
        } else {
            Decision::Phong
        }
    }

    /// The vertex rule: flat or Gouraud from the triangle's own vertex data
    /// when [`gouraud_error_bound`] proves the choice within the budget
    /// (no lighting between the vertices), `None` where the bound does not
    /// apply or is too loose and the seven samples must decide.
    ///
    /// The bound is tried in two steps: first with the cheaper worst-segment
    /// extent ([`Extent::Segment`], no enclosing radii to compute), which
    /// settles most triangles of a fine mesh; only where that one is too
    /// loose with the enclosing radii ([`Extent::Enclosing`], about five
    /// times tighter), which settles many triangles of a medium mesh that
    /// would otherwise need the samples. Both are sound, so either decision
    /// is.
    #[inline]
    fn decide_from_vertices(
        &self,
        material: &Material,
        lobe: &Lobe,
        position: [Vec3; 3],
        normal: [Vec3; 3],
        vertex: [Vec3; 3],
        budget: &FrameBudget<'_>,
    ) -> Option<Decision> {
        let low = vertex[0].min(vertex[1]).min(vertex[2]);
        let high = vertex[0].max(vertex[1]).max(vertex[2]);
        // A clamped vertex may hide how far above 1 it was: Gouraud then
        // interpolates values the bound does not describe.
        if high.max_element() >= 1.0 {
            return None;
        }
        let (lights, specular, eye) = (self.lights, self.specular, self.eye);
        let looser = error_bound(
            material,
            lobe,
            lights,
            specular,
            eye,
            position,
            normal,
            ShapeTerms::Counted,
            Extent::Segment,
        )?;
        // `None` from the looser bound: it does not apply, nor does the other.
        self.choose_from_bound(looser, low, high, budget)
            .or_else(|| {
                let tight =
                    gouraud_error_bound(material, lobe, lights, specular, eye, position, normal)?;
                self.choose_from_bound(tight, low, high, budget)
            })
    }

    /// Flat, Gouraud or neither for a triangle whose vertex colours lie
    /// between `low` and `high` and whose |Phong − Gouraud| is at most
    /// `bound` (linear, per channel).
    #[inline(always)]
    fn choose_from_bound(
        &self,
        bound: Vec3,
        low: Vec3,
        high: Vec3,
        budget: &FrameBudget<'_>,
    ) -> Option<Decision> {
        let error = bound + Vec3::splat(budget.skipped_linear);
        // Phong's level on the triangle is at least Gouraud's less the error.
        let slope = code_slope3(self.encoding, (low - error).max(Vec3::ZERO));
        if ((high - low + error) * slope).max_element() <= budget.sampled_codes {
            Some(Decision::Flat)
        } else if (error * slope).max_element() <= budget.sampled_codes {
            Some(Decision::Gouraud)
        } else {
            None
        }
    }

    /// Whether the triangle's seven samples are dense enough for the
    /// specular lobe: true when the material has no specular, when the
    /// normals' spread is small against the lobe width (within
    /// [`LOBE_FRACTION`] of it), or when no light's highlight can come within
    /// the budget of a code anywhere on the triangle (its half vector is too
    /// far from every normal the triangle interpolates). Cosines throughout,
    /// no inverse trigonometry.
    fn highlight_resolved(
        &self,
        lobe: &Lobe,
        material: &Material,
        position: [Vec3; 3],
        normal: [Vec3; 3],
        darkest: f32,
        budget: &FrameBudget<'_>,
    ) -> bool {
        if !lobe.has_specular {
            return true;
        }
        let centroid_normal = (normal[0] + normal[1] + normal[2]).normalize_or_zero();
        if centroid_normal == Vec3::ZERO {
            return false;
        }
        let cos_spread = normal
            .iter()
            .map(|&n| centroid_normal.dot(n.normalize_or_zero()))
            .fold(1.0f32, f32::min)
            .clamp(-1.0, 1.0);
        if cos_spread >= lobe.cos_resolved {
            return true;
        }
        let sin_spread = (1.0 - cos_spread * cos_spread).max(0.0).sqrt();
        // Codes per unit of linear light at the triangle's darkest level
        // (the encoding is steepest in the dark).
        let slope = code_slope(self.encoding, darkest);
        let centroid = (position[0] + position[1] + position[2]) / 3.0;
        for light in self.lights.iter().filter(|l| l.has_specular()) {
            let mut nearest = f32::INFINITY;
            // The largest cosine between the mean normal and a half vector.
            let mut cos_half = -1.0f32;
            for p in [centroid, position[0], position[1], position[2]] {
                let (to_light, distance) = light.to_light(p);
                let to_eye = (self.eye - p).normalize_or_zero();
                let half = (to_light + to_eye).normalize_or_zero();
                cos_half = cos_half.max(centroid_normal.dot(half));
                nearest = nearest.min(distance);
            }
            let reach = match *light.kind() {
                LightKind::Directional { .. } => 1.0,
                LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => {
                    attenuation.factor(nearest)
                }
            };
            let peak = (material.ks() * light.specular()).max_element() * reach * slope;
            if peak < budget.sampled_codes {
                continue;
            }
            // The cosine of the smallest angle a normal inside the spread can
            // make with the half vector: cos(max(θ_h − spread, 0)), then that
            // angle times the rate, clamped to a right angle.
            let cos_half = cos_half.clamp(-1.0, 1.0);
            let cos_nearest = if cos_half >= cos_spread {
                1.0
            } else {
                let sin_half = (1.0 - cos_half * cos_half).max(0.0).sqrt();
                let c = cos_half * cos_spread + sin_half * sin_spread;
                if lobe.rate == 2.0 {
                    2.0 * c * c - 1.0
                } else {
                    c
                }
            };
            if cos_nearest <= 0.0 {
                continue;
            }
            if peak * cos_nearest.min(1.0).powf(lobe.alpha) >= budget.sampled_codes {
                return false;
            }
        }
        true
    }
}

/// Normal spreads up to this cosine (about 11.5°) are bounded from the
/// vertices ([`gouraud_error_bound`]); wider ones are left to the samples.
const BOUNDED_COS_SPREAD: f32 = 0.98;

/// The largest angle (radians) a triangle may subtend from a light or the
/// eye for [`gouraud_error_bound`] to apply.
const BOUNDED_SUBTENSE: f32 = 0.25;

/// Slack on the Taylor bound of [`gouraud_error_bound`] for what it leaves
/// out: the renormalised normal's angle is not exactly linear along a
/// segment (a third-order term at these spreads).
const TAYLOR_SLACK: f32 = 1.1;

/// A light's falloff on one triangle (distance attenuation, range window
/// and spot cone together), as [`gouraud_error_bound`] needs it: an upper
/// bound of its value on the triangle, and bounds of its first and second
/// derivatives along any segment inside the triangle (parameter 0 … 1),
/// both relative to that value.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Falloff {
    /// At least the falloff's largest value on the triangle.
    max: f32,
    /// `A₁ ≥ max |F'| / max`.
    slope: f32,
    /// `A₂ ≥ max |F''| / max`.
    curvature: f32,
}

impl Falloff {
    /// A constant factor `max`.
    const fn constant(max: f32) -> Falloff {
        Falloff {
            max,
            slope: 0.0,
            curvature: 0.0,
        }
    }

    /// The product `F·G` (the product rule on the relative bounds).
    fn times(self, other: Falloff) -> Falloff {
        Falloff {
            max: self.max * other.max,
            slope: self.slope + other.slope,
            curvature: self.curvature + 2.0 * self.slope * other.slope + other.curvature,
        }
    }
}

/// What a light's falloff does on one triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
enum FalloffOn {
    /// Bounded as given.
    Bounded(Falloff),
    /// Zero everywhere on the triangle: the light adds nothing there.
    Dark,
    /// A kink or a step inside the triangle (the range's cut-off, a hard
    /// cone edge): no Taylor bound.
    Unbounded,
}

/// Whether [`gouraud_error_bound`] counts the derivatives of the range
/// window and the spot cone (the tests' broken variant leaves them out).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ShapeTerms {
    /// The bound as documented.
    Counted,
    /// Window and cone taken as constant at their largest value: a
    /// deliberately broken bound, for the negative test.
    #[cfg_attr(not(test), allow(dead_code))]
    Ignored,
}

/// The distance attenuation with its range window on a triangle whose
/// points lie between `nearest` and `farthest` from the light, with
/// segments at most `segment` long (`psi` = `segment / nearest`).
///
/// `1/D(d)`, `D = a + b·d + c·d²`: in `d`, `r₁ = |(1/D)'/(1/D)| = D'/D`,
/// at most `(b + 2c·far)/D(near)` and at most `2/d`, and
/// `|(1/D)''/(1/D)| = |2r₁² − 2c/D| ≤ r₂ = max(2r₁², 2c/D(near))`; along a
/// segment `|d'| ≤ L` and `d'' = (L² − d'²)/d`, so `A₁ = r₁·L` and
/// `A₂ = max(r₂, r₁/near)·L²` (at most `2ψ` and `8ψ²`). The window
/// `w = 1 − (d/R)⁴` (inside the range; 0 beyond it, a kink at `R`) has
/// `|w'| ≤ 4q³·L/R` and `|w''| ≤ 12q²·(L/R)²` with `q = farthest / R`; its
/// value is bounded by 1, so these are also its relative bounds.
fn attenuation_falloff(
    attenuation: &Attenuation,
    nearest: f32,
    farthest: f32,
    segment: f32,
    psi: f32,
    shape_terms: ShapeTerms,
) -> FalloffOn {
    let denominator = attenuation.constant()
        + attenuation.linear() * nearest
        + attenuation.quadratic() * nearest * nearest;
    let r1 = ((attenuation.linear() + 2.0 * attenuation.quadratic() * farthest) / denominator)
        .min(2.0 / nearest);
    let r2 = (2.0 * r1 * r1).max(2.0 * attenuation.quadratic() / denominator);
    let inverse = Falloff {
        // With a range, `factor` includes the window's value at `nearest`.
        max: attenuation.factor(nearest),
        slope: (r1 * segment).min(2.0 * psi),
        curvature: (r2.max(r1 / nearest) * segment * segment).min(8.0 * psi * psi),
    };
    let Some(range) = attenuation.range() else {
        return FalloffOn::Bounded(inverse);
    };
    if nearest >= range {
        return FalloffOn::Dark;
    }
    if farthest >= range {
        return FalloffOn::Unbounded;
    }
    if shape_terms == ShapeTerms::Ignored {
        return FalloffOn::Bounded(inverse);
    }
    // The window's derivatives are bounded relative to 1, not to its value
    // at `nearest` (which may be near 0): `1/D(near)` times them.
    let q = farthest / range;
    let along = segment / range;
    let window = Falloff {
        max: 1.0,
        slope: 4.0 * q * q * q * along,
        curvature: 12.0 * q * q * along * along,
    };
    FalloffOn::Bounded(
        Falloff {
            max: 1.0 / denominator,
            ..inverse
        }
        .times(window),
    )
}

/// Margin, in the cosine of the angle to a spot's axis, by which a
/// triangle must clear a cone boundary to count as inside or outside it
/// (covers the rounding of the reflection crate's own cone test).
const CONE_MARGIN: f32 = 1e-5;

/// The spot cone's factor on a triangle whose points are seen from the
/// light within `half_angle` of `from_light` (the unit direction from the
/// light to the centroid), at distances of at least `nearest`, with
/// segments `psi = segment / nearest` of it.
///
/// The factor is `S(u)`, `u = (cos φ − cos outer)·k` clamped to [0, 1],
/// `S = 3u² − 2u³`: C¹ with `|S'| ≤ 1.5` and `|S''| ≤ 6` (also across
/// u = 0 and 1, where S' vanishes, so Taylor's bound holds across the
/// smooth edge). Along a segment, `|(cos φ)'| ≤ ψ` and `|(cos φ)''| ≤ 3ψ²`
/// (the unit vector to a point moving on a line), so `|s'| ≤ 1.5·k·ψ` and
/// `|s''| ≤ (6k² + 4.5k)·ψ²`. A hard edge (`inner == outer`) is a step: no
/// bound where the triangle straddles it.
fn cone_falloff(
    from_light: Vec3,
    axis: Vec3,
    inner_angle: f32,
    outer_angle: f32,
    half_angle: f32,
    psi: f32,
    shape_terms: ShapeTerms,
) -> FalloffOn {
    let cos_centre = from_light.dot(axis).clamp(-1.0, 1.0);
    let sin_centre = (1.0 - cos_centre * cos_centre).max(0.0).sqrt();
    let (sin_half, cos_half) = half_angle.sin_cos();
    // cos of the largest and the smallest angle to the axis on the triangle.
    let cos_widest = cos_centre * cos_half - sin_centre * sin_half;
    let cos_narrowest = if sin_centre <= sin_half && cos_centre > 0.0 {
        1.0
    } else {
        cos_centre * cos_half + sin_centre * sin_half
    };
    let cos_outer = outer_angle.cos();
    if cos_narrowest < cos_outer - CONE_MARGIN {
        return FalloffOn::Dark;
    }
    let band = inner_angle.cos() - cos_outer;
    if cos_widest >= inner_angle.cos() + CONE_MARGIN {
        // Inside the inner cone everywhere: the factor is 1.
        return FalloffOn::Bounded(Falloff::constant(1.0));
    }
    let k = 1.0 / band;
    if !(band > 0.0 && k.is_finite()) {
        // A hard edge crosses the triangle.
        return FalloffOn::Unbounded;
    }
    FalloffOn::Bounded(match shape_terms {
        ShapeTerms::Counted => Falloff {
            max: 1.0,
            slope: 1.5 * k * psi,
            curvature: (6.0 * k * k + 4.5 * k) * psi * psi,
        },
        ShapeTerms::Ignored => Falloff::constant(1.0),
    })
}

/// An upper bound, per channel in linear light, on |Phong − Gouraud| (both
/// before clamping) anywhere on the triangle, from its vertex data alone:
/// `None` where the bound does not apply (normals not unit or spread wider
/// than [`BOUNDED_COS_SPREAD`], a triangle subtending more than
/// [`BOUNDED_SUBTENSE`] from a light or the eye, a diffuse terminator, a
/// light's range or a hard spot edge crossing it, a Blinn half vector near
/// zero).
///
/// Per light and term `T = c·F(p)·g(θ)` (`g = cos θ` for diffuse,
/// `cos^α θ` for specular, `F` the light's falloff: [`Falloff`]), Taylor's
/// theorem on the triangle gives `|T − I T| ≤ ½ max |T''|` with the second
/// derivative taken along any segment from a point to a vertex (parameter
/// 0 … 1), and `|T''| ≤ c·F_max·(A₂ + 2·A₁·G₁·Θ + M·Θ²)`: `Θ` the most the
/// lobe's angle can change along such a segment (normals spread `s` from
/// their mean: 2s, `r·v` doubles it; plus the triangle's subtense `ψ` from
/// the light and the eye), `A₁`, `A₂` the falloff's relative first and
/// second derivatives ([`attenuation_falloff`], [`cone_falloff`]; 0 for a
/// directional light), `G₁ = max |g'|` (1, or `√α`), `M = max |g''|` (1,
/// or `α` for `α ≥ 2`). The specular term is also bounded by its largest
/// value on the triangle (Phong's and Gouraud's are both between 0 and
/// it), whichever is smaller.
#[inline(always)]
pub(crate) fn gouraud_error_bound(
    material: &Material,
    lobe: &Lobe,
    lights: &[Light],
    specular: Specular,
    eye: Vec3,
    position: [Vec3; 3],
    normal: [Vec3; 3],
) -> Option<Vec3> {
    error_bound(
        material,
        lobe,
        lights,
        specular,
        eye,
        position,
        normal,
        ShapeTerms::Counted,
        Extent::Enclosing,
    )
}

/// How big [`gouraud_error_bound`] takes a triangle to be in its Taylor
/// terms (the tests' broken variant takes it too small).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Extent {
    /// The radii of the smallest circles enclosing the vertices and the
    /// vertex normals ([`enclosing_radius`]): the bound as documented.
    Enclosing,
    /// The inscribed circles' radii instead: a deliberately broken bound
    /// (too small by a factor of two and more), for the negative test.
    #[cfg_attr(not(test), allow(dead_code))]
    Inscribed,
    /// The worst case of one segment (`2·radius`, `2s`): the bound of
    /// session 4, sound and up to four times looser (the tests compare).
    #[cfg_attr(not(test), allow(dead_code))]
    Segment,
}

/// The radius of the smallest circle enclosing three points: half the
/// longest side when the triangle is right or obtuse, else its
/// circumradius `|a|·|b|·|c| / (2·|a × b|)`. It is also the largest
/// weighted spread `max Σ wᵢ·|pᵢ − Σ wⱼ·pⱼ|²` (the square root of it) over
/// barycentric weights `w`: `Σ wᵢ·|pᵢ − q|² = R² − |q − o|²` for the
/// circumcentre `o`, largest at `q = o` when `o` is inside, else on the
/// longest side (`w_a·w_b·|a − b|² ≤ |a − b|²/4`).
fn enclosing_radius(p: [Vec3; 3]) -> f32 {
    let sides = [p[1] - p[0], p[2] - p[1], p[0] - p[2]];
    let squared = sides.map(Vec3::length_squared);
    let longest = squared[0].max(squared[1]).max(squared[2]);
    let sum = squared[0] + squared[1] + squared[2];
    if 2.0 * longest >= sum {
        // Right or obtuse: the longest side is a diameter of the circle.
        return 0.5 * longest.sqrt();
    }
    let cross = sides[0].cross(sides[2]).length_squared();
    (squared[0] * squared[1] * squared[2] / (4.0 * cross)).sqrt()
}

/// The radius of the circle inscribed in three points' triangle (the
/// broken variant's too small extent).
#[cfg_attr(not(test), allow(dead_code))]
fn inscribed_radius(p: [Vec3; 3]) -> f32 {
    let sides = [p[1] - p[0], p[2] - p[1], p[0] - p[2]];
    let perimeter: f32 = sides.iter().map(|s| s.length()).sum();
    sides[0].cross(sides[2]).length() / perimeter.max(f32::MIN_POSITIVE)
}

/// [`gouraud_error_bound`], or with `shape_terms` or `extent` a broken or
/// a looser variant. Inlined, so that each call site's constant variant
/// folds away.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn error_bound(
    material: &Material,
    lobe: &Lobe,
    lights: &[Light],
    specular: Specular,
    eye: Vec3,
    position: [Vec3; 3],
    normal: [Vec3; 3],
    shape_terms: ShapeTerms,
    extent: Extent,
) -> Option<Vec3> {
    for n in normal {
        if (n.length_squared() - 1.0).abs() > 1e-3 {
            return None;
        }
    }
    let mean_normal = (normal[0] + normal[1] + normal[2]).normalize_or_zero();
    let cos_spread = normal
        .iter()
        .map(|&n| mean_normal.dot(n))
        .fold(1.0f32, f32::min);
    if mean_normal == Vec3::ZERO || cos_spread < BOUNDED_COS_SPREAD {
        return None;
    }
    // 1 − cos s ≥ s²/2 · (1 − s²/12), and s < 0.21 here.
    let spread = (2.01 * (1.0 - cos_spread)).max(0.0).sqrt();
    let centroid = (position[0] + position[1] + position[2]) / 3.0;
    let radius = position
        .iter()
        .map(|&p| p.distance(centroid))
        .fold(0.0f32, f32::max);
    // Every segment inside the triangle is at most twice the radius long.
    let segment = 2.0 * radius;
    // The Taylor terms weight the segments from a point to the vertices by
    // the point's barycentrics (`½·Σ wᵢ·|Tᵢ''|`, each a quadratic form with
    // non-negative coefficients in the segment's length `ℓᵢ` and in how far
    // the normal turns along it, `θᵢ ≤ |nᵢ − Σ wⱼ·nⱼ| / cos s`: the
    // unnormalised normal moves by `nᵢ − Σ wⱼ·nⱼ` and is at least `cos s`
    // long), so by Cauchy–Schwarz their root-mean-square values bound them:
    // the enclosing radii of the vertices and of the normals
    // ([`enclosing_radius`]), never more than the worst case of one segment
    // (`2·radius` and `2s`).
    let (length, turn) = match extent {
        Extent::Enclosing => (
            enclosing_radius(position).min(segment),
            (enclosing_radius(normal) / cos_spread).min(2.0 * spread),
        ),
        Extent::Inscribed => (inscribed_radius(position), inscribed_radius(normal)),
        Extent::Segment => (segment, 2.0 * spread),
    };
    let eye_distance = eye.distance(centroid) - radius;
    let has_specular = lobe.has_specular;
    let (to_eye, eye_subtense) = if has_specular {
        if eye_distance <= 0.0 || segment > BOUNDED_SUBTENSE * eye_distance {
            return None;
        }
        ((eye - centroid).normalize_or_zero(), length / eye_distance)
    } else {
        (Vec3::ZERO, 0.0)
    };
    let mut error = Vec3::ZERO;
    for light in lights {
        // `light_subtense` for the Taylor terms, `light_reach` the worst case.
        let (to_light, light_subtense, falloff, light_reach) = match *light.kind() {
            LightKind::Directional { direction } => (-direction, 0.0, Falloff::constant(1.0), 0.0),
            LightKind::Point {
                position: at,
                attenuation,
            }
            | LightKind::Spot {
                position: at,
                attenuation,
                ..
            } => {
                let distance = at.distance(centroid);
                let nearest = distance - radius;
                if nearest <= 0.0 || segment > BOUNDED_SUBTENSE * nearest {
                    return None;
                }
                // The Taylor terms' subtense (the worst case, `2·radius /
                // nearest`, is below `BOUNDED_SUBTENSE`).
                let psi = length / nearest;
                let to_light = (at - centroid) / distance;
                let farthest = distance + radius;
                let mut falloff = match attenuation_falloff(
                    &attenuation,
                    nearest,
                    farthest,
                    length,
                    psi,
                    shape_terms,
                ) {
                    FalloffOn::Bounded(falloff) => falloff,
                    FalloffOn::Dark => continue,
                    FalloffOn::Unbounded => return None,
                };
                if let LightKind::Spot {
                    direction,
                    inner_angle,
                    outer_angle,
                    ..
                } = *light.kind()
                {
                    match cone_falloff(
                        -to_light,
                        direction,
                        inner_angle,
                        outer_angle,
                        radius / nearest,
                        psi,
                        shape_terms,
                    ) {
                        FalloffOn::Bounded(cone) => falloff = falloff.times(cone),
                        FalloffOn::Dark => continue,
                        FalloffOn::Unbounded => return None,
                    }
                }
                (to_light, psi, falloff, segment / nearest)
            }
        };
        let Falloff {
            max: att_max,
            slope: a1,
            curvature: a2,
        } = falloff;
        // Diffuse: the angle between normal and light moves at most this far
        // from the centroid's anywhere on the triangle.
        let cos_centroid = mean_normal.dot(to_light);
        let reach = spread + 0.5 * light_reach;
        if cos_centroid < -reach {
            // Facing away everywhere: neither term lights any point.
            continue;
        }
        if cos_centroid <= reach {
            // The terminator may cross the triangle (the clamp's kink).
            return None;
        }
        let theta = turn + light_subtense;
        let curvature = a2 + 2.0 * a1 * theta + theta * theta;
        error += material.kd() * light.diffuse() * (0.5 * TAYLOR_SLACK * att_max * curvature);
        if !has_specular || !light.has_specular() {
            continue;
        }
        // Specular: the lobe's angle at the centroid, how far it moves on
        // the triangle (`reach`, the worst case) and along the Taylor
        // terms' segments (`turns`: twice the mean normal's `turn / 2` and
        // the subtenses).
        let eye_reach = segment / (eye_distance.max(f32::MIN_POSITIVE));
        let (cos_lobe, reach, turns) = match specular {
            Specular::Reflect => {
                let reflected = mean_normal * (2.0 * cos_centroid) - to_light;
                (
                    reflected.dot(to_eye),
                    2.0 * spread + 0.5 * (light_reach + eye_reach),
                    2.0 * (turn + 0.5 * (light_subtense + eye_subtense)),
                )
            }
            Specular::Halfway => {
                let sum = to_light + to_eye;
                let sum_length = sum.length();
                if sum_length < 0.5 {
                    return None;
                }
                (
                    mean_normal.dot(sum / sum_length),
                    spread + (light_reach + eye_reach) / sum_length,
                    2.0 * (0.5 * turn + (light_subtense + eye_subtense) / sum_length),
                )
            }
        };
        let cos_lobe = cos_lobe.clamp(-1.0, 1.0);
        // At least the largest lobe cosine on the triangle, cos(max(θ − r, 0))
        // for the reach r, without a libm call: cos r lies between
        // 1 − r²/2 and 1 − r²/2 + r⁴/24 and sin r is at most r (r ≥ 0), so
        // cos θ·cos r + sin θ·sin r is at most the same with the bound of
        // cos r that the sign of cos θ calls for and r for sin r; cos θ at
        // or above 1 − r²/2 may mean θ ≤ r, where the cosine is 1.
        let reach = reach.min(std::f32::consts::PI);
        let reach_squared = reach * reach;
        let cos_reach_low = 1.0 - 0.5 * reach_squared;
        let cos_nearest = if cos_lobe >= cos_reach_low {
            1.0
        } else {
            let sin_lobe = (1.0 - cos_lobe * cos_lobe).max(0.0).sqrt();
            let cos_reach = if cos_lobe >= 0.0 {
                cos_reach_low + reach_squared * reach_squared / 24.0
            } else {
                cos_reach_low
            };
            cos_lobe * cos_reach + sin_lobe * reach
        };
        if cos_nearest <= 0.0 {
            continue;
        }
        let peak = cos_nearest.min(1.0).powf(lobe.alpha);
        let bound = if lobe.alpha >= 2.0 {
            let theta = turns;
            let curvature = a2 + 2.0 * a1 * lobe.alpha.sqrt() * theta + lobe.alpha * theta * theta;
            (0.5 * TAYLOR_SLACK * curvature).min(peak)
        } else {
            peak
        };
        error += material.ks() * light.specular() * (att_max * bound);
    }
    error.is_finite().then_some(error)
}

/// The adaptive resolve stage: each pixel's triangle decided on first sight,
/// flat and Gouraud pixels from the decision, the Phong ones (and, two-sided,
/// every back-facing one) lit per pixel, four lanes per `shade_x4` call.
struct AdaptiveResolve<'a, 'g, 'x, 'v, S> {
    context: &'a ShadeContext<'g, 'x>,
    sink: &'a S,
    /// One [`Decision::code`] per triangle ([`UNDECIDED`] until its first
    /// visible pixel).
    decisions: &'a [AtomicU8],
    budget: &'a FrameBudget<'v>,
}

impl<S: PixelSink> AdaptiveResolve<'_, '_, '_, '_, S> {
    /// The pixel's colour from its triangle's decision, or `None` where it
    /// is lit per pixel.
    #[inline(always)]
    fn decided_color(&self, visible: &Visible) -> Option<Vec3> {
        if self.context.two_sided && !visible.front_facing {
            // Decisions are made for the front side.
            return None;
        }
        let triangle = visible.triangle;
        let decision = self.decision(triangle);
        if decision == Decision::Phong {
            return None;
        }
        let [a, b, c] = self.vertex_colors(triangle);
        Some(if decision == Decision::Flat {
            (a + b + c) / 3.0
        } else {
            let w = visible.barycentric;
            a * w.x + b * w.y + c * w.z
        })
    }

    /// The triangle's decision, made here if this is its first visible
    /// pixel.
    #[inline(always)]
    fn decision(&self, triangle: u32) -> Decision {
        let cell = &self.decisions[triangle as usize];
        // Acquire: the vertex colours the decision lit are visible here. Two
        // threads deciding one triangle at once store the same code.
        Decision::from_code(cell.load(Ordering::Acquire)).unwrap_or_else(|| {
            let decided = self.context.decide(triangle, self.budget);
            cell.store(decided.code(), Ordering::Release);
            decided
        })
    }

    /// Whether every covered lane of `row` is lit per pixel, as
    /// [`decided_color`](Self::decided_color) would say: a back face of a
    /// two-sided draw (not decided), or a triangle decided Phong. Decides
    /// the triangles it looks at, as the per-lane path would.
    #[inline(always)]
    fn all_lit_per_pixel(&self, row: &VisibleRow) -> bool {
        (0..ROW_LANES)
            .filter(|&k| row.mask & (1 << k) != 0)
            .all(|k| {
                (self.context.two_sided && row.front_facing & (1 << k) == 0)
                    || self.decision(row.triangle[k]) == Decision::Phong
            })
    }

    /// The triangle's vertex colours.
    #[inline(always)]
    fn vertex_colors(&self, triangle: u32) -> [Vec3; 3] {
        let [a, b, c] = self.context.geometry.triangles[triangle as usize];
        let colors = self.budget.vertex_colors;
        [colors[a as usize], colors[b as usize], colors[c as usize]]
    }
}

impl<S: PixelSink> Resolve<S::Pixel> for AdaptiveResolve<'_, '_, '_, '_, S> {
    /// Neither a decision nor lighting reads the depth.
    #[inline(always)]
    fn reads_depth(&self) -> bool {
        false
    }

    #[inline(always)]
    fn resolve(&self, _x: u32, _y: u32, visible: &Visible) -> S::Pixel {
        let color = self
            .decided_color(visible)
            .unwrap_or_else(|| self.context.pixel_color(visible));
        self.sink.pixel(color)
    }

    #[inline(always)]
    fn resolve_x4(&self, _x: u32, _y: u32, visible: &[Option<Visible>; 4], out: &mut [S::Pixel]) {
        // The common case of a larger triangle: four covered pixels of one
        // front-facing triangle, decided once.
        if let [Some(first), Some(b), Some(c), Some(d)] = visible
            && out.len() >= 4
            && [b, c, d].iter().all(|v| v.triangle == first.triangle)
            && (!self.context.two_sided || visible.iter().flatten().all(|v| v.front_facing))
        {
            match self.decision(first.triangle) {
                Decision::Phong => {
                    // Bit-identical to `pixel_color` lane by lane.
                    let colors = self.context.pixel_colors_x4(visible);
                    out[..4].copy_from_slice(&self.sink.pixels_x4(Vec3x4::from_array(colors)));
                }
                Decision::Flat => {
                    let [a, b, c] = self.vertex_colors(first.triangle);
                    out[..4].fill(self.sink.pixel((a + b + c) / 3.0));
                }
                Decision::Gouraud => {
                    let weights = [0, 1, 2].map(|i| {
                        Vec4::from_array(visible.map(|v| v.map_or(0.0, |v| v.barycentric[i])))
                    });
                    let colors = self.vertex_colors(first.triangle);
                    out[..4].copy_from_slice(&self.sink.pixels_x4(gouraud_x4(&colors, weights)));
                }
            }
            return;
        }
        // Mixed lanes: each its decided colour or, lit per pixel, Phong's
        // (bit-identical to `pixel_color` lane by lane); one encode of four.
        let mut colors = [Vec3::ZERO; 4];
        let mut per_pixel: [Option<Visible>; 4] = [None; 4];
        let mut any = false;
        for (k, color) in colors.iter_mut().enumerate() {
            if let Some(v) = &visible[k] {
                match self.decided_color(v) {
                    Some(decided) => *color = decided,
                    None => {
                        per_pixel[k] = Some(*v);
                        any = true;
                    }
                }
            }
        }
        if any {
            let lit = self.context.pixel_colors_x4(&per_pixel);
            for (k, color) in colors.iter_mut().enumerate() {
                if per_pixel[k].is_some() {
                    *color = lit[k];
                }
            }
        }
        let pixels = self.sink.pixels_x4(Vec3x4::from_array(colors));
        for (k, slot) in out.iter_mut().enumerate().take(4) {
            if visible[k].is_some() {
                *slot = pixels[k];
            }
        }
    }

    /// A run of eight lanes on one front-facing triangle is decided once and,
    /// flat or Gouraud, written from the row's lanes directly (no
    /// [`Visible`] per pixel, four lanes per encode); Phong, through Phong's
    /// own run path ([`PhongResolve`]: one eight-lane evaluation). Rows of
    /// several triangles go half by half through
    /// [`resolve_x4`](Self::resolve_x4). The same pixels either way.
    #[inline(always)]
    fn resolve_row(&self, x: u32, y: u32, row: &VisibleRow, out: &mut [S::Pixel]) {
        let front = !self.context.two_sided || row.front_facing & row.mask == row.mask;
        let decided = if row.one_triangle && front {
            Some(self.decision(row.triangle[0]))
        } else {
            None
        };
        match decided {
            Some(Decision::Flat) => {
                let [a, b, c] = self.vertex_colors(row.triangle[0]);
                let pixel = self.sink.pixel((a + b + c) / 3.0);
                for (k, slot) in out.iter_mut().enumerate().take(ROW_LANES) {
                    if row.mask & (1 << k) != 0 {
                        *slot = pixel;
                    }
                }
            }
            Some(Decision::Gouraud) => {
                let colors = self.vertex_colors(row.triangle[0]);
                for h in 0..2 {
                    let mask = (row.mask >> (4 * h)) & 0xf;
                    if mask == 0 {
                        continue;
                    }
                    let weights = [0, 1, 2].map(|i| row.barycentric[i][h]);
                    let pixels = self.sink.pixels_x4(gouraud_x4(&colors, weights));
                    for (j, slot) in out.iter_mut().skip(4 * h).take(4).enumerate() {
                        if mask & (1 << j) != 0 {
                            *slot = pixels[j];
                        }
                    }
                }
            }
            Some(Decision::Phong) => {
                // Phong's own run path (one eight-lane evaluation for a full
                // run): the pixels of `pixel_color` lane by lane, as below.
                let phong = PhongResolve {
                    context: self.context,
                    sink: self.sink,
                };
                phong.resolve_row(x, y, row, out);
            }
            None if self.all_lit_per_pixel(row) => {
                // Several triangles, every covered lane lit per pixel (Phong
                // decisions, or back faces of a two-sided draw): Phong's run
                // path, which evaluates a mixed run of one material at once.
                let phong = PhongResolve {
                    context: self.context,
                    sink: self.sink,
                };
                phong.resolve_row(x, y, row, out);
            }
            None => {
                for h in 0..2 {
                    let start = 4 * h;
                    let end = (start + 4).min(out.len());
                    if (row.mask >> start) & 0xf == 0 || start >= end {
                        continue;
                    }
                    self.resolve_x4(x + start as u32, y, &row.quad(h), &mut out[start..end]);
                }
            }
        }
    }
}

/// How [`ShadeContext::draw_adaptive`] draws a frame: a closed set, chosen
/// per frame from the triangles' mean projected size ([`Route::of_frame`])
/// and a sampled estimate of what the route saves ([`FrameEstimate`]).
/// Every route gives each visible pixel the colour of its triangle's
/// decision (the same pixels: tested route against route).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Route {
    /// Triangles so small that nearly all would be lit per pixel without a
    /// decision ([`all_small`]), or a frame whose sampled estimate says
    /// that the other route would not gain ([`FrameEstimate::route`]):
    /// Phong's own resolve ([`AllPhong`]).
    AllPhong,
    /// A visibility pass, then [`AdaptiveResolve`] once per visible pixel.
    Deferred,
    /// Split by decision: two forward passes over one full-frame depth
    /// buffer ([`AdaptiveResolve::draw_split`], one-sided frames). The
    /// front-facing on-screen triangles are decided before the draw; those
    /// decided flat are drawn first, one precomputed pixel each and nothing
    /// interpolated (flat's price per pixel, not Gouraud's), then every
    /// other triangle forward ([`AdaptiveForward`]: each fragment that
    /// passes the depth test shaded by its triangle's decision at once,
    /// Gouraud's and Phong's pixels from the rasterizer's own barycentrics),
    /// the front-facing ones first. No visibility pass, no resolve;
    /// fragments later overdrawn are shaded too, which larger triangles
    /// make rare on convex shapes.
    Split,
}

/// [`Route::of_frame`] splits a frame by decision where there is at most
/// one triangle per this many target pixels (half of them facing away).
/// Set by measurement (instructions per frame, the chart's 512² one-thread
/// frames, split against deferred): split is 3–10 % cheaper on the
/// lat-long spheres N = 8 … 48 (29 target pixels a triangle at N = 48),
/// icosphere levels 3 and 4 and the taxi; 4 % dearer at N = 64 (16 pixels)
/// and 41 % on the teapot (17 pixels, much overdraw), 7 % on the torus
/// (114 pixels, but concave: overdrawn front faces are shaded).
const SPLIT_PIXELS_PER_TRIANGLE: f32 = 24.0;

#[cfg(test)]
thread_local! {
    /// The tests' override of [`Route::of_frame`] on this thread (the
    /// route is chosen on the thread that calls `render`).
    pub(crate) static FORCED_ROUTE: std::cell::Cell<Option<Route>> =
        const { std::cell::Cell::new(None) };
}

#[cfg(test)]
thread_local! {
    /// The tests' switch on this thread: whether the estimate's decisions
    /// are kept for the draw (`true`, as outside the tests) or the draw
    /// decides every triangle afresh.
    pub(crate) static KEEP_ESTIMATE: std::cell::Cell<bool> =
        const { std::cell::Cell::new(true) };
    /// The tests' deliberately broken estimate on this thread: its
    /// triangles' vertices lit with the normal reversed.
    pub(crate) static BROKEN_ESTIMATE: std::cell::Cell<bool> =
        const { std::cell::Cell::new(false) };
}

#[cfg(test)]
thread_local! {
    /// The tests' deliberately broken forward route on this thread: rows
    /// of back faces handed to the resolve as front-facing.
    pub(crate) static BROKEN_FORWARD_FACING: std::cell::Cell<bool> =
        const { std::cell::Cell::new(false) };
}

impl Route {
    /// The route for `triangles` triangles on `target_pixels` pixels:
    /// [`Route::AllPhong`] for [`all_small`] frames, [`Route::Split`] for
    /// one-sided frames whose triangles average at least
    /// [`SPLIT_PIXELS_PER_TRIANGLE`] target pixels (and whose corners fit
    /// `u32` indices), [`Route::Deferred`] otherwise (two-sided frames
    /// included: the split's facing test, in floating point, could
    /// disagree with the rasterizer's on a triangle seen edge-on, and a
    /// back face must not take its front's decision).
    pub(crate) fn of_frame(triangles: usize, target_pixels: usize, two_sided: bool) -> Route {
        #[cfg(test)]
        if let Some(route) = FORCED_ROUTE.with(std::cell::Cell::get) {
            return route;
        }
        if all_small(triangles, target_pixels) {
            Route::AllPhong
        } else if !two_sided
            && triangles as f32 * SPLIT_PIXELS_PER_TRIANGLE <= target_pixels as f32
            && triangles
                .checked_mul(3)
                .is_some_and(|n| n <= u32::MAX as usize)
        {
            Route::Split
        } else {
            Route::Deferred
        }
    }
}

/// The corners of the triangles `ids` (of `triangles`, over the vertices
/// `clip`) as vertices of their own, carrying the unit barycentric of
/// their corner (`Vec3::X`, `Y`, `Z`), and the triangles over them
/// (`[3k, 3k + 1, 3k + 2]` for the `k`-th id): the rasterizer's
/// interpolated varying of a fragment is then its perspective-correct
/// barycentrics with respect to the original triangle (`1·w₀ + 0·w₁ +
/// 0·w₂ = w₀`), the [`Visible::barycentric`] the deferred route gets, and
/// positions, and so clipping, coverage and depth, are those of the shared
/// mesh.
pub(crate) fn corner_vertices(
    clip: &[Vec4],
    triangles: &[[u32; 3]],
    ids: &[u32],
) -> (Vec<ClipVertex<Vec3>>, Vec<[u32; 3]>) {
    const CORNER: [Vec3; 3] = [Vec3::X, Vec3::Y, Vec3::Z];
    let corners: Vec<[ClipVertex<Vec3>; 3]> = ids
        .par_iter()
        .with_min_len(TRIANGLE_CHUNK)
        .map(|&t| {
            let triangle = triangles[t as usize];
            [0, 1, 2].map(|i| ClipVertex {
                position: clip[triangle[i] as usize],
                varying: CORNER[i],
            })
        })
        .collect();
    let indices = (0..corners.len() as u32)
        .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
        .collect();
    (corners.into_flattened(), indices)
}

/// The second pass of [`Route::Split`]: each fragment
/// (or row of eight) handed to [`AdaptiveResolve`] as the [`Visible`]
/// (or [`VisibleRow`]) the deferred route would give it, so a pixel gets
/// the same colour by either route: its triangle decided on first sight
/// (a pure function of the triangle), flat and Gouraud from the vertex
/// colours, Phong (and two-sided back faces) lit per pixel. The varyings
/// are the corners' barycentrics ([`corner_vertices`]).
struct AdaptiveForward<'r, 'a, 'g, 'x, 'v, S> {
    resolve: &'r AdaptiveResolve<'a, 'g, 'x, 'v, S>,
    /// The frame's triangle id of each submitted triangle.
    ids: &'r [u32],
    /// Per frame triangle: non-zero once it has been shaded ([`shown`]).
    shown: &'r [AtomicU8],
    /// The tests' broken variant: rows handed over as front-facing
    /// whatever their facing ([`BROKEN_FORWARD_FACING`]).
    #[cfg(test)]
    rows_taken_front: bool,
}

impl<S> AdaptiveForward<'_, '_, '_, '_, '_, S> {
    /// The frame's id of submitted triangle `triangle`.
    #[inline(always)]
    fn frame_id(&self, triangle: u32) -> u32 {
        let id = self.ids[triangle as usize];
        shown(self.shown, id);
        id
    }

    /// Whether `row`'s lanes face the viewer.
    #[inline(always)]
    fn takes_front<V>(&self, row: &FragmentRow<V>) -> bool {
        #[cfg(test)]
        if self.rows_taken_front {
            return true;
        }
        row.front_facing
    }
}

impl<S: PixelSink> FragmentShader<Vec3, S::Pixel> for AdaptiveForward<'_, '_, '_, '_, '_, S> {
    /// Never discards; the pixel is a function of the fragment (the
    /// decision is a function of its triangle).
    const ORDER_FREE: bool = true;

    #[inline(always)]
    fn shade(&self, fragment: &Fragment<Vec3>) -> Option<S::Pixel> {
        let visible = Visible {
            triangle: self.frame_id(fragment.triangle),
            barycentric: fragment.varying,
            depth: fragment.depth,
            front_facing: fragment.front_facing,
        };
        Some(self.resolve.resolve(fragment.x, fragment.y, &visible))
    }

    /// The row as a one-triangle [`VisibleRow`]: the lanes outside the mask
    /// (unspecified in a fragment row, finite or not) take the first
    /// covered lane's weights, as a visibility row's uncovered lanes hold a
    /// covered lane's values.
    #[inline(always)]
    fn shade_row(&self, row: &FragmentRow<Vec3>, out: &mut [S::Pixel]) -> u8 {
        if row.mask == 0 {
            return 0;
        }
        let Some((_, weights)) = row.interpolation() else {
            // Not interpolated (never for a `Vec3` varying under the
            // adaptive draw's perspective interpolation): lane by lane.
            for (k, slot) in out.iter_mut().enumerate().take(ROW_LANES) {
                if row.mask & (1 << k) != 0
                    && let Some(pixel) = self.shade(&row.fragment(k))
                {
                    *slot = pixel;
                }
            }
            return row.mask;
        };
        let mut barycentric = *weights;
        if row.mask != 0xff {
            let first = row.mask.trailing_zeros() as usize;
            for w in &mut barycentric {
                let fill = w[first / 4][first % 4];
                for (h, half) in w.iter_mut().enumerate() {
                    let mut lanes = half.to_array();
                    for (j, lane) in lanes.iter_mut().enumerate() {
                        if row.mask & (1 << (4 * h + j)) == 0 {
                            *lane = fill;
                        }
                    }
                    *half = Vec4::from_array(lanes);
                }
            }
        }
        let visible = VisibleRow {
            mask: row.mask,
            one_triangle: true,
            triangle: [self.frame_id(row.triangle); ROW_LANES],
            barycentric,
            depth: row.depth,
            front_facing: if self.takes_front(row) { 0xff } else { 0 },
        };
        self.resolve.resolve_row(row.x, row.y, &visible, out);
        row.mask
    }
}

/// Where [`AdaptiveResolve::draw_split`] draws a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pass {
    /// Front-facing, on screen and decided flat: the first pass.
    Flat,
    /// Front-facing and on screen, decided Gouraud or Phong: the second
    /// pass, first.
    Front,
    /// Anything else (back-facing, degenerate, crossing the eye plane, off
    /// screen): the second pass, last, decided on first sight.
    Rest,
}

/// [`Route::Split`]'s first pass: each flat-decided triangle's one pixel,
/// looked up (no varyings, nothing interpolated).
struct FlatPass<'p, P> {
    /// Per submitted triangle.
    pixels: &'p [P],
    /// The frame's id of each submitted triangle.
    ids: &'p [u32],
    /// Per frame triangle: non-zero once it has been shaded ([`shown`]).
    shown: &'p [AtomicU8],
}

impl<P: Copy + Sync> FragmentShader<(), P> for FlatPass<'_, P> {
    #[inline(always)]
    fn shade(&self, fragment: &Fragment<()>) -> Option<P> {
        shown(self.shown, self.ids[fragment.triangle as usize]);
        Some(self.pixels[fragment.triangle as usize])
    }

    #[inline(always)]
    fn shade_row(&self, row: &FragmentRow<()>, out: &mut [P]) -> u8 {
        shown(self.shown, self.ids[row.triangle as usize]);
        let pixel = self.pixels[row.triangle as usize];
        for (k, slot) in out.iter_mut().enumerate().take(ROW_LANES) {
            if row.mask & (1 << k) != 0 {
                *slot = pixel;
            }
        }
        row.mask
    }
}

/// Marks frame triangle `triangle` as shaded (a load first, so that the
/// cache line is only written once).
#[inline(always)]
fn shown(cells: &[AtomicU8], triangle: u32) {
    let cell = &cells[triangle as usize];
    if cell.load(Ordering::Relaxed) == 0 {
        cell.store(1, Ordering::Relaxed);
    }
}

/// Whether all three clip positions lie outside one plane of the view
/// volume's sides (x, y against ±w): no pixel of the triangle is on screen.
#[inline(always)]
fn off_screen(clip: [Vec4; 3]) -> bool {
    let all = |f: fn(Vec4) -> bool| clip.iter().all(|&c| f(c));
    all(|c| c.x > c.w) || all(|c| c.x < -c.w) || all(|c| c.y > c.w) || all(|c| c.y < -c.w)
}

/// Whether the triangle with clip positions `clip` is in front of the eye
/// (no w ≤ 0), not wholly off screen and [`faces`] the viewer: the
/// triangles the split route draws first and the estimate samples.
#[inline(always)]
fn front_on_screen(clip: [Vec4; 3], counter_clockwise: bool) -> bool {
    !clip.iter().any(|c| c.w <= 0.0) && !off_screen(clip) && faces(clip, counter_clockwise)
}

/// Whether the triangle with clip positions `clip` (all with w > 0) faces
/// the viewer: its NDC area's sign, counter-clockwise or clockwise front
/// faces (a float twin of the rasterizer's fixed-point test, which may
/// disagree on a triangle seen edge-on).
#[inline(always)]
fn faces(clip: [Vec4; 3], counter_clockwise: bool) -> bool {
    let [p, q, r] = clip.map(|c| glam::Vec2::new(c.x, c.y) / c.w);
    let area = (q - p).perp_dot(r - p);
    if counter_clockwise {
        area > 0.0
    } else {
        area < 0.0
    }
}

impl<S: PixelSink> AdaptiveResolve<'_, '_, '_, '_, S> {
    /// [`Route::Split`]: decides every front-facing on-screen triangle
    /// before the draw (in parallel; a decision is a pure function of the
    /// triangle), clears `target` and a full-frame depth buffer, draws the
    /// flat-decided triangles with their one pixel each ([`FlatPass`]),
    /// then the rest over the same depth ([`AdaptiveForward`]),
    /// front-facing ones first, each pass in
    /// submission order. A pixel's nearest triangle is the deferred route's
    /// except where two triangles of different passes (or the second pass's
    /// two halves) have exactly the same depth there, where the earlier
    /// pass wins instead of the earlier submission.
    ///
    /// Returns per frame triangle whether a fragment of it was shaded: the
    /// triangles `Frame::adaptive_counts` counts on this route (those
    /// decided but never drawn, such as front faces that cover no pixel
    /// centre, are left out, as the deferred route never decides them).
    fn draw_split(
        &self,
        rasterizer: &Rasterizer,
        clear: S::Pixel,
        target: &mut Buffer2d<S::Pixel>,
    ) -> Vec<AtomicU8> {
        let g = self.context.geometry;
        let counter_clockwise = rasterizer.config().front_face == FrontFace::CounterClockwise;
        let passes: Vec<Pass> = (0..g.triangles.len())
            .into_par_iter()
            .with_min_len(TRIANGLE_CHUNK / 4)
            .map(|t| {
                let clip = g.triangles[t].map(|i| g.clip[i as usize]);
                if !front_on_screen(clip, counter_clockwise) {
                    Pass::Rest
                } else if self.decision(t as u32) == Decision::Flat {
                    Pass::Flat
                } else {
                    Pass::Front
                }
            })
            .collect();
        let passes = &passes;
        let ids_of =
            |pass: Pass| (0..g.triangles.len() as u32).filter(move |&t| passes[t as usize] == pass);
        let flat_ids: Vec<u32> = ids_of(Pass::Flat).collect();
        let rest_ids: Vec<u32> = ids_of(Pass::Front).chain(ids_of(Pass::Rest)).collect();
        let pixels: Vec<S::Pixel> = flat_ids
            .iter()
            .map(|&t| {
                let [a, b, c] = self.vertex_colors(t);
                self.sink.pixel((a + b + c) / 3.0)
            })
            .collect();
        let positions: Vec<ClipVertex<()>> = g
            .clip
            .iter()
            .map(|&position| ClipVertex {
                position,
                varying: (),
            })
            .collect();
        let flat_triangles: Vec<[u32; 3]> =
            flat_ids.iter().map(|&t| g.triangles[t as usize]).collect();
        let mut depth = Buffer2d::new(
            target.width(),
            target.height(),
            rasterizer.config().clear_depth,
        );
        target.fill(clear);
        let shown: Vec<AtomicU8> = (0..g.triangles.len()).map(|_| AtomicU8::new(0)).collect();
        let flat = FlatPass {
            pixels: &pixels,
            ids: &flat_ids,
            shown: &shown,
        };
        rasterizer.draw_with_depth(&positions, &flat_triangles, &flat, target, &mut depth);
        let (corners, corner_triangles) = corner_vertices(&g.clip, &g.triangles, &rest_ids);
        let shader = AdaptiveForward {
            resolve: self,
            ids: &rest_ids,
            shown: &shown,
            #[cfg(test)]
            rows_taken_front: BROKEN_FORWARD_FACING.with(std::cell::Cell::get),
        };
        rasterizer.draw_with_depth(&corners, &corner_triangles, &shader, target, &mut depth);
        shown
    }
}

/// The index of `material` in `materials`, which it borrows from (as
/// `Geometry::material_of_triangle` returns it): its offset in the slice.
#[inline]
fn material_index(materials: &[Material], material: &Material) -> usize {
    let offset = std::ptr::from_ref(material)
        .addr()
        .wrapping_sub(materials.as_ptr().addr());
    let index = offset / size_of::<Material>();
    debug_assert!(std::ptr::eq(&materials[index], material));
    index.min(materials.len().saturating_sub(1))
}

/// [`Decision::code`] of a triangle not decided yet.
const UNDECIDED: u8 = 0;

/// [`Method::Adaptive`]'s choice for one triangle, one byte per triangle
/// in a frame (the colours live in the per-vertex cells).
///
/// [`Method::Adaptive`]: crate::Method::Adaptive
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
enum Decision {
    /// One colour: the mean of the (clamped) vertex colours.
    Flat = 0,
    /// The (clamped) vertex colours, interpolated.
    Gouraud = 1,
    /// Lit per pixel.
    Phong = 2,
}

impl Decision {
    /// The cell value (never [`UNDECIDED`]); `self as usize` is the index
    /// into `Frame::adaptive_counts`.
    fn code(self) -> u8 {
        self as u8 + 1
    }

    /// The decision stored as `code`, `None` for [`UNDECIDED`].
    fn from_code(code: u8) -> Option<Decision> {
        match code {
            1 => Some(Decision::Flat),
            2 => Some(Decision::Gouraud),
            3 => Some(Decision::Phong),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    //! [`gouraud_error_bound`] against the error it bounds, measured on a
    //! dense barycentric grid of random small triangles.

    use super::*;
    use lucerna_reflection::{Attenuation, shade};
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    use std::cell::RefCell;
    use std::collections::HashMap;

    /// The kinds of light the cases draw from.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    enum Kind {
        Directional,
        Point,
        /// A point light with a range near the triangle's distance.
        Ranged,
        /// A spot light with a smooth edge (inner < outer).
        SmoothSpot,
        /// A spot light with a hard edge (inner = outer).
        HardSpot,
    }

    /// One random configuration: a small triangle on the unit sphere with
    /// jittered normals, a light of one [`Kind`], an eye, a material.
    #[derive(Clone, Debug)]
    struct Case {
        kind: Kind,
        position: [Vec3; 3],
        normal: [Vec3; 3],
        light: Light,
        eye: Vec3,
        material: Material,
        specular: Specular,
    }

    fn unit(v: [f32; 3]) -> Vec3 {
        Vec3::from_array(v).normalize_or(Vec3::Z)
    }

    /// The light of a case at `distance` along `to_light` from the
    /// triangle's `centre`: `range_share` scales the range (a share of the
    /// distance), `outer` / `inner_share` shape the cone, whose axis is
    /// turned off the triangle by `axis_offset` (a share of `outer`) along
    /// `sideways`.
    #[allow(clippy::too_many_arguments)]
    fn light_of(
        kind: Kind,
        centre: Vec3,
        to_light: Vec3,
        distance: f32,
        range_share: f32,
        outer: f32,
        inner_share: f32,
        axis_offset: f32,
        sideways: Vec3,
    ) -> Light {
        let position = centre + to_light * distance;
        let attenuation = Attenuation::new(1.0, 0.09, 0.032).unwrap();
        let axis = {
            let onto = -to_light;
            let side =
                (sideways - onto * sideways.dot(onto)).normalize_or(onto.any_orthonormal_vector());
            let turn = axis_offset * outer;
            onto * turn.cos() + side * turn.sin()
        };
        let spot = |inner_angle: f32| LightKind::Spot {
            position,
            direction: axis,
            attenuation,
            inner_angle,
            outer_angle: outer,
        };
        let kind = match kind {
            Kind::Directional => LightKind::Directional {
                direction: -to_light,
            },
            Kind::Point => LightKind::Point {
                position,
                attenuation,
            },
            Kind::Ranged => LightKind::Point {
                position,
                attenuation: attenuation.with_range(range_share * distance).unwrap(),
            },
            Kind::SmoothSpot => spot(inner_share * outer),
            Kind::HardSpot => spot(outer),
        };
        Light::new(kind, Vec3::splat(0.1), Vec3::splat(1.6), Vec3::splat(1.6)).unwrap()
    }

    /// Where the lights of [`cases_with`] put their range and cone.
    #[derive(Clone, Debug)]
    struct Placement {
        /// The range, as a share of the light's distance to the triangle.
        range_share: std::ops::Range<f32>,
        /// The cone's outer half-angle, radians.
        outer: std::ops::Range<f32>,
        /// The inner half-angle as a share of the outer one.
        inner_share: std::ops::Range<f32>,
        /// The axis's angle off the triangle, as a share of the outer one.
        axis_offset: std::ops::Range<f32>,
    }

    /// Anywhere: inside, outside and across range and cone.
    fn cases() -> impl Strategy<Value = Case> {
        cases_with(Placement {
            range_share: 1.0..1.6,
            outer: 0.05..1.5,
            inner_share: 0.0..0.9,
            axis_offset: 0.0..1.3,
        })
    }

    /// Near the range's end and in the cone's smooth edge, where the window
    /// and the cone change fastest.
    fn edge_cases() -> impl Strategy<Value = Case> {
        cases_with(Placement {
            range_share: 1.0..1.15,
            outer: 0.05..0.6,
            inner_share: 0.3..0.95,
            axis_offset: 0.5..1.0,
        })
    }

    fn cases_with(placement: Placement) -> impl Strategy<Value = Case> {
        let direction = || prop::array::uniform3(-1.0f32..1.0);
        let kind = prop::sample::select(vec![
            Kind::Directional,
            Kind::Point,
            Kind::Ranged,
            Kind::SmoothSpot,
            Kind::HardSpot,
        ]);
        let light = (
            kind,
            placement.range_share,
            placement.outer,
            placement.inner_share,
            placement.axis_offset,
            direction(),
        );
        (
            (
                direction(),
                prop::array::uniform3(direction()),
                prop::array::uniform3(direction()),
                0.002f32..0.12,
            ),
            (direction(), 1.5f32..6.0, light),
            (direction(), 0.0f32..1.0, 1.0f32..300.0, any::<bool>()),
        )
            .prop_map(
                |(
                    (centre, offsets, jitter, size),
                    (to_light, distance, (kind, range_share, outer, inner_share, offset, side)),
                    (to_eye, ks, alpha, blinn),
                )| {
                    let centre = unit(centre);
                    let position =
                        offsets.map(|o| (centre + Vec3::from_array(o) * size).normalize());
                    // Normals off the sphere's by up to half the size.
                    let mut normal = position;
                    for (n, j) in normal.iter_mut().zip(jitter) {
                        *n = (*n + Vec3::from_array(j) * (0.5 * size)).normalize();
                    }
                    let light = light_of(
                        kind,
                        centre,
                        unit(to_light),
                        distance,
                        range_share,
                        outer,
                        inner_share,
                        offset,
                        Vec3::from_array(side),
                    );
                    Case {
                        kind,
                        position,
                        normal,
                        light,
                        eye: (centre + unit(to_eye)).normalize() * (distance * 0.8 + 0.5),
                        material: Material::new(
                            Vec3::splat(0.08),
                            Vec3::new(0.7, 0.385, 0.21),
                            Vec3::splat(ks),
                            alpha,
                            Vec3::ZERO,
                        )
                        .unwrap(),
                        specular: if blinn {
                            Specular::Halfway
                        } else {
                            Specular::Reflect
                        },
                    }
                },
            )
    }

    /// The largest |Phong − Gouraud| per channel (unclamped) over a
    /// barycentric grid of the triangle.
    fn measured_error(case: &Case) -> Vec3 {
        let lights = [case.light];
        let lit = |p: Vec3, n: Vec3| shade(&case.material, &lights, case.specular, p, n, case.eye);
        let vertex = [0, 1, 2].map(|i| lit(case.position[i], case.normal[i]));
        const STEPS: u32 = 24;
        let mut worst = Vec3::ZERO;
        for i in 0..=STEPS {
            for j in 0..=STEPS - i {
                let w = Vec3::new(i as f32, j as f32, (STEPS - i - j) as f32) / STEPS as f32;
                let blend = |v: [Vec3; 3]| v[0] * w.x + v[1] * w.y + v[2] * w.z;
                let phong = lit(blend(case.position), blend(case.normal).normalize());
                worst = worst.max((phong - blend(vertex)).abs());
            }
        }
        worst
    }

    fn bound_with(case: &Case, shape_terms: ShapeTerms) -> Option<Vec3> {
        bound_of(case, shape_terms, Extent::Enclosing)
    }

    /// The bound of `case` with the Taylor terms' triangle size `extent`.
    fn bound_with_extent(case: &Case, extent: Extent) -> Option<Vec3> {
        bound_of(case, ShapeTerms::Counted, extent)
    }

    fn bound_of(case: &Case, shape_terms: ShapeTerms, extent: Extent) -> Option<Vec3> {
        error_bound(
            &case.material,
            &Lobe::new(&case.material, case.specular, LOBE_FRACTION),
            &[case.light],
            case.specular,
            case.eye,
            case.position,
            case.normal,
            shape_terms,
            extent,
        )
    }

    fn bound(case: &Case) -> Option<Vec3> {
        gouraud_error_bound(
            &case.material,
            &Lobe::new(&case.material, case.specular, LOBE_FRACTION),
            &[case.light],
            case.specular,
            case.eye,
            case.position,
            case.normal,
        )
    }

    fn runner(cases: u32) -> TestRunner {
        let config = Config {
            cases,
            ..Config::default()
        };
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[6; 32]))
    }

    /// Random cases per run of the bound tests.
    const CASES: u32 = 1000;

    /// Whether `measured` stays within `bound` (with f32 rounding slack).
    fn holds(measured: Vec3, bound: Vec3) -> bool {
        measured.cmple(bound + Vec3::splat(2e-6)).all()
    }

    /// How often the bound applied per [`Kind`] (by name), and to how many
    /// cases with a measured error above 1e-4; fails on the first case
    /// whose measured error exceeds its bound.
    fn check_bound(strategy: impl Strategy<Value = Case>) -> (HashMap<String, u32>, u32) {
        let applied = RefCell::new(HashMap::<String, u32>::new());
        let lit = std::cell::Cell::new(0u32);
        // How close the measured error comes to its bound (lit cases).
        let tightest = std::cell::Cell::new(0.0f32);
        runner(CASES)
            .run(&strategy, |case| {
                if let Some(bound) = bound(&case) {
                    *applied
                        .borrow_mut()
                        .entry(format!("{:?}", case.kind))
                        .or_default() += 1;
                    let measured = measured_error(&case);
                    if measured.max_element() > 1e-4 {
                        lit.set(lit.get() + 1);
                        let ratio = (measured / bound.max(Vec3::splat(1e-12))).max_element();
                        tightest.set(tightest.get().max(ratio));
                    }
                    prop_assert!(
                        holds(measured, bound),
                        "measured {measured} > bound {bound} for {case:?}"
                    );
                }
                Ok(())
            })
            .unwrap();
        println!("largest measured / bound share: {:.3}", tightest.get());
        (applied.into_inner(), lit.get())
    }

    #[test]
    fn the_vertex_bound_holds_on_every_grid_point() {
        for (name, (applied, lit)) in [
            ("anywhere", check_bound(cases())),
            ("at the edges", check_bound(edge_cases())),
        ] {
            println!(
                "{name}: the bound applied to {applied:?} of {CASES}, {lit} with an error above 1e-4"
            );
            // The rule must apply to most of these small triangles, to every
            // kind of light, and to many lit ones (not only dark sides).
            let total: u32 = applied.values().sum();
            assert!(total > CASES / 2, "{name}: {applied:?}");
            for kind in ["Directional", "Point", "Ranged", "SmoothSpot", "HardSpot"] {
                let count = applied.get(kind).copied().unwrap_or(0);
                assert!(count > 30, "{name}, {kind}: {applied:?}");
            }
            assert!(lit > CASES / 5, "{name}: {lit}");
        }
    }

    /// The enclosing radius is the largest barycentric spread of the points
    /// (checked on a grid of weights), for acute, right, obtuse and
    /// degenerate triangles; the inscribed radius is smaller.
    #[test]
    fn the_enclosing_radius_is_the_largest_weighted_spread() {
        let spread = |p: [Vec3; 3]| {
            const STEPS: u32 = 60;
            let mut worst = 0.0f32;
            for i in 0..=STEPS {
                for j in 0..=STEPS - i {
                    let w = [i, j, STEPS - i - j].map(|k| k as f32 / STEPS as f32);
                    let q = p[0] * w[0] + p[1] * w[1] + p[2] * w[2];
                    let s: f32 = (0..3).map(|k| w[k] * (p[k] - q).length_squared()).sum();
                    worst = worst.max(s);
                }
            }
            worst.sqrt()
        };
        let equilateral = [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-0.5, 0.75f32.sqrt(), 0.0),
            Vec3::new(-0.5, -(0.75f32.sqrt()), 0.0),
        ];
        let right = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let obtuse = [
            Vec3::ZERO,
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(1.0, 0.5, 0.3),
        ];
        let degenerate = [Vec3::ZERO, Vec3::X, Vec3::new(3.0, 0.0, 0.0)];
        for (name, p, expected) in [
            ("equilateral", equilateral, 1.0),
            ("right", right, 0.5f32.sqrt()),
            ("obtuse", obtuse, 2.0),
            ("degenerate", degenerate, 1.5),
        ] {
            let r = enclosing_radius(p);
            assert!((r - expected).abs() < 1e-5, "{name}: {r} != {expected}");
            let measured = spread(p);
            assert!(measured <= r * (1.0 + 1e-5), "{name}: {measured} > {r}");
            assert!(measured >= r * 0.99, "{name}: {measured} well below {r}");
            assert!(inscribed_radius(p) < 0.51 * r, "{name}");
        }
    }

    /// The bound with the triangle's size taken as its inscribed circle
    /// (too small) is exceeded: the extent of the Taylor terms matters, so
    /// the check above can fail on it. The sound bound is never looser than
    /// session 4's worst-segment one, and on these cases much tighter.
    #[test]
    fn the_bound_with_too_small_an_extent_is_exceeded() {
        let exceeded = std::cell::Cell::new(0u32);
        let ratios = RefCell::new(Vec::new());
        let result = runner(CASES).run(&cases(), |case| {
            if let Some(sound) = bound(&case) {
                let old = bound_with_extent(&case, Extent::Segment).unwrap();
                prop_assert!(sound.cmple(old).all(), "{sound} > {old}");
                if old.max_element() > 1e-6 {
                    ratios
                        .borrow_mut()
                        .push(sound.max_element() / old.max_element());
                }
                if let Some(broken) = bound_with_extent(&case, Extent::Inscribed)
                    && !holds(measured_error(&case), broken)
                {
                    exceeded.set(exceeded.get() + 1);
                }
            }
            Ok(())
        });
        assert!(result.is_ok(), "{result:?}");
        let mut ratios = ratios.into_inner();
        ratios.sort_by(f32::total_cmp);
        let median = ratios[ratios.len() / 2];
        println!(
            "too small an extent: exceeded {} times; sound / session-4 bound: median {median:.3} of {}",
            exceeded.get(),
            ratios.len()
        );
        assert!(exceeded.get() >= 20, "{}", exceeded.get());
        assert!(median < 0.5, "{median}");
    }

    /// The negative control: the bound of the same triangle without its
    /// specular terms (as if ks were 0) is exceeded, so the check above can
    /// fail and the specular part of the bound is needed.
    #[test]
    fn the_bound_without_its_specular_terms_is_exceeded() {
        let exceeded = std::cell::Cell::new(0u32);
        let result = runner(CASES).run(&cases(), |case| {
            let matte = Material::new(
                case.material.ka(),
                case.material.kd(),
                Vec3::ZERO,
                case.material.shininess(),
                Vec3::ZERO,
            )
            .unwrap();
            let diffuse_only = Case {
                material: matte,
                ..case.clone()
            };
            if bound(&case).is_some()
                && let Some(diffuse) = bound(&diffuse_only)
                && !holds(measured_error(&case), diffuse)
            {
                exceeded.set(exceeded.get() + 1);
            }
            Ok(())
        });
        assert!(result.is_ok());
        assert!(exceeded.get() > 0, "the diffuse-only bound always held");
    }

    /// The case with only what a range window changes: one normal (the
    /// mean), no specular, and (for a ranged light) attenuation by the
    /// window alone, so that the other terms of the bound are small.
    fn window_only(case: &Case) -> Case {
        let mean = (case.normal[0] + case.normal[1] + case.normal[2]).normalize();
        let light = match *case.light.kind() {
            LightKind::Point {
                position,
                attenuation,
            } if attenuation.range().is_some() => Light::new(
                LightKind::Point {
                    position,
                    attenuation: Attenuation::NONE
                        .with_range(attenuation.range().unwrap())
                        .unwrap(),
                },
                case.light.ambient(),
                case.light.diffuse(),
                case.light.specular(),
            )
            .unwrap(),
            _ => case.light,
        };
        Case {
            normal: [mean; 3],
            light,
            material: Material::new(
                case.material.ka(),
                case.material.kd(),
                Vec3::ZERO,
                case.material.shininess(),
                Vec3::ZERO,
            )
            .unwrap(),
            ..case.clone()
        }
    }

    #[test]
    fn the_vertex_bound_holds_where_only_the_window_changes() {
        let (applied, lit) = check_bound(edge_cases().prop_map(|c| window_only(&c)));
        println!("window only: the bound applied to {applied:?} of {CASES}, {lit} lit");
        assert!(
            applied.get("Ranged").copied().unwrap_or(0) > 30,
            "{applied:?}"
        );
    }

    /// The negative control of the falloff terms: with the range window and
    /// the spot cone taken as constant at their largest value (their
    /// derivatives left out) the bound is exceeded by ranged and by
    /// smooth-edged spot lights, so those terms are needed and the checks
    /// above can fail on them.
    #[test]
    fn the_bound_without_its_window_and_cone_terms_is_exceeded() {
        let exceeded = RefCell::new(HashMap::<String, u32>::new());
        let result = runner(CASES).run(&edge_cases(), |case| {
            for case in [case.clone(), window_only(&case)] {
                if bound(&case).is_some()
                    && let Some(broken) = bound_with(&case, ShapeTerms::Ignored)
                    && !holds(measured_error(&case), broken)
                {
                    *exceeded
                        .borrow_mut()
                        .entry(format!("{:?}", case.kind))
                        .or_default() += 1;
                }
            }
            Ok(())
        });
        assert!(result.is_ok());
        let exceeded = exceeded.into_inner();
        println!("the broken bound was exceeded by {exceeded:?}");
        for kind in ["Ranged", "SmoothSpot"] {
            assert!(
                exceeded.get(kind).copied().unwrap_or(0) >= 5,
                "{kind}: {exceeded:?}"
            );
        }
        // Without a window or a cone the two variants are the same bound.
        for kind in ["Directional", "Point", "HardSpot"] {
            assert_eq!(exceeded.get(kind), None, "{exceeded:?}");
        }
    }

    /// A fine sphere under a smooth-edged spot whose edge crosses it and a
    /// point light whose range ends on it, for the end-to-end check.
    fn spot_and_range_scene() -> crate::Scene {
        let attenuation = Attenuation::new(1.0, 0.09, 0.032).unwrap();
        let spot_at = Vec3::new(1.5, 1.5, 3.0);
        let spot = Light::new(
            LightKind::Spot {
                position: spot_at,
                direction: Vec3::new(0.3, -0.2, 0.0) - spot_at,
                attenuation,
                inner_angle: 0.12,
                outer_angle: 0.26,
            },
            Vec3::splat(0.1),
            Vec3::splat(1.4),
            Vec3::splat(1.4),
        )
        .unwrap();
        let ranged = Light::new(
            LightKind::Point {
                position: Vec3::new(-2.0, 0.5, 1.5),
                attenuation: attenuation.with_range(2.9).unwrap(),
            },
            Vec3::ZERO,
            Vec3::new(0.5, 0.7, 1.2),
            Vec3::new(0.5, 0.7, 1.2),
        )
        .unwrap();
        crate::Scene {
            objects: vec![crate::Object {
                name: "sphere".to_owned(),
                mesh: lucerna_mesh::shapes::uv_sphere(1.0, 256, 128),
                material: Material::new(
                    Vec3::splat(0.05),
                    Vec3::new(0.7, 0.45, 0.3),
                    Vec3::splat(0.5),
                    40.0,
                    Vec3::ZERO,
                )
                .unwrap(),
                world_from_object: glam::Mat4::IDENTITY,
            }],
            lights: vec![spot, ranged],
            camera: Some(crate::Camera {
                eye: Vec3::new(0.0, 0.0, 3.5),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y_degrees: 35.0,
                near: 0.1,
                far: 100.0,
            }),
        }
    }

    /// The largest channel difference between two frames (background
    /// pixels are equal in both: the same geometry).
    fn max_difference(a: &crate::Frame, b: &crate::Frame) -> u8 {
        a.pixels
            .iter()
            .zip(&b.pixels)
            .flat_map(|(p, q)| (0..3).map(move |c| p[c].abs_diff(q[c])))
            .max()
            .unwrap_or(0)
    }

    /// A frame of tiny triangles (the whole-frame short cut, [`all_small`])
    /// is Phong's, byte for byte, and counts its visible triangles as
    /// Phong; the same mesh at a size where triangles are larger is not
    /// Phong's (so the comparison can fail), and triangles below
    /// [`SMALL_TRIANGLE_PIXELS`] are Phong there too.
    #[test]
    fn tiny_triangles_are_lit_per_pixel() {
        let mut scene = spot_and_range_scene();
        scene.lights.truncate(1);
        let render = |method, size: u32| {
            crate::render(
                &scene,
                &crate::RenderOptions {
                    width: size,
                    height: size,
                    method,
                    ..crate::RenderOptions::default()
                },
            )
        };
        let triangles = scene.triangle_count();
        let small = 64;
        assert!(all_small(triangles, (small * small) as usize));
        let adaptive = render(crate::Method::Adaptive, small);
        assert_eq!(adaptive.pixels, render(crate::Method::Phong, small).pixels);
        let [flat, gouraud, phong] = adaptive.adaptive_counts.unwrap();
        assert_eq!((flat, gouraud), (0, 0));
        assert!(phong > 100, "{phong}");
        let large = 1024;
        assert!(!all_small(triangles, (large * large) as usize));
        let adaptive = render(crate::Method::Adaptive, large);
        let counts = adaptive.adaptive_counts.unwrap();
        println!("at {large}²: {counts:?}");
        assert!(counts[0] + counts[1] > 1000, "{counts:?}");
        assert!(max_difference(&adaptive, &render(crate::Method::Phong, large)) > 0);
    }

    #[test]
    fn projected_pixels_are_the_screen_area() {
        let half = glam::Vec2::new(50.0, 25.0);
        // NDC (0,0), (1,0), (0,1) at w = 2: (0,0), (0.5,0), (0,0.5) → 25 × 12.5 / 2.
        let clip = [
            Vec4::new(0.0, 0.0, 0.0, 2.0),
            Vec4::new(1.0, 0.0, 0.0, 2.0),
            Vec4::new(0.0, 1.0, 0.0, 2.0),
        ];
        assert!((projected_pixels(clip, half) - 156.25).abs() < 1e-3);
        let behind = [clip[0], clip[1], Vec4::new(0.0, 1.0, 0.0, -1.0)];
        assert_eq!(projected_pixels(behind, half), f32::INFINITY);
    }

    #[test]
    fn spot_edges_and_range_ends_stay_within_one_code_of_phong() {
        let scene = spot_and_range_scene();
        // Large enough that the triangles are decided (not all lit per
        // pixel as tiny ones: `all_small`, `SMALL_TRIANGLE_PIXELS`).
        let render = |method, tolerance_codes| {
            crate::render(
                &scene,
                &crate::RenderOptions {
                    width: 1600,
                    height: 1200,
                    method,
                    encoding: Encoding::Srgb,
                    tolerance_codes,
                    ..crate::RenderOptions::default()
                },
            )
        };
        let phong = render(crate::Method::Phong, 1.0);
        let adaptive = render(crate::Method::Adaptive, 1.0);
        let counts = adaptive.adaptive_counts.unwrap();
        assert!(counts[0] + counts[1] > counts[2], "{counts:?}");
        let worst = max_difference(&adaptive, &phong);
        println!("adaptive at 1 code: {worst} codes off Phong, shares {counts:?}");
        assert!(worst <= 1, "{worst} codes off Phong ({counts:?})");
        // The vertex rule covers the cone's edge and the range's end: on many
        // triangles their terms are in the bound (it differs without them).
        let object = &scene.objects[0];
        let (mesh, material) = (&object.mesh, &object.material);
        let normals = mesh.normals().unwrap();
        let lobe = Lobe::new(material, Specular::Reflect, LOBE_FRACTION);
        let eye = scene.camera.unwrap().eye;
        let shaped = mesh
            .indices()
            .iter()
            .filter(|t| {
                let position = t.map(|i| mesh.positions()[i as usize]);
                let normal = t.map(|i| normals[i as usize]);
                let bound = |terms| {
                    error_bound(
                        material,
                        &lobe,
                        &scene.lights,
                        Specular::Reflect,
                        eye,
                        position,
                        normal,
                        terms,
                        Extent::Enclosing,
                    )
                };
                bound(ShapeTerms::Counted).is_some_and(|b| Some(b) != bound(ShapeTerms::Ignored))
            })
            .count();
        println!("{shaped} triangles bounded with their cone or window terms");
        assert!(shaped > 2000, "{shaped}");
        // Negative control: at a tolerance of 6 codes the same comparison
        // fails, so it can.
        let loose = max_difference(&render(crate::Method::Adaptive, 6.0), &phong);
        assert!(loose > 1, "{loose}");
    }

    /// The route tests' scenes: (name, scene, two-sided, culls). Mixed
    /// decisions (a coarse sphere with a sharp highlight beside a finer
    /// torus of another material), near-plane clipping (a floor reaching
    /// behind the eye), and back faces in view (a plane seen from below,
    /// two-sided or not, with a sphere in front of it).
    fn route_scenes() -> Vec<(&'static str, crate::Scene, bool, lucerna_raster::CullMode)> {
        use glam::Mat4;
        use lucerna_mesh::shapes;
        use lucerna_raster::CullMode;
        let material = |kd: Vec3, ks: f32, shininess: f32| {
            Material::new(
                Vec3::splat(0.08),
                kd,
                Vec3::splat(ks),
                shininess,
                Vec3::ZERO,
            )
            .unwrap()
        };
        let object = |name: &str, mesh, material, world_from_object| crate::Object {
            name: name.to_owned(),
            mesh,
            material,
            world_from_object,
        };
        let light = Light::point(Vec3::new(2.0, 3.0, 4.0), Vec3::ONE).unwrap();
        let fill = Light::new(
            LightKind::Directional {
                direction: Vec3::new(0.3, -1.0, -0.4),
            },
            Vec3::splat(0.05),
            Vec3::splat(0.4),
            Vec3::splat(0.4),
        )
        .unwrap();
        let mixed = crate::Scene {
            objects: vec![
                object(
                    "coarse sphere",
                    shapes::uv_sphere(1.0, 12, 6),
                    material(Vec3::new(0.7, 0.5, 0.3), 0.8, 200.0),
                    Mat4::from_translation(Vec3::new(-1.2, 0.0, 0.0)),
                ),
                object(
                    "torus",
                    shapes::torus(0.8, 0.3, 48, 24),
                    material(Vec3::new(0.3, 0.5, 0.7), 0.2, 10.0),
                    Mat4::from_translation(Vec3::new(1.2, 0.0, 0.0)) * Mat4::from_rotation_x(1.0),
                ),
            ],
            lights: vec![light, fill],
            camera: Some(crate::Camera {
                eye: Vec3::new(0.0, 0.5, 5.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                ..crate::Camera::default()
            }),
        };
        let clipped = crate::Scene {
            objects: vec![
                object(
                    "floor",
                    shapes::plane(20.0, 6),
                    material(Vec3::new(0.6, 0.6, 0.5), 0.5, 60.0),
                    Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)),
                ),
                object(
                    "sphere",
                    shapes::uv_sphere(1.0, 16, 8),
                    material(Vec3::new(0.7, 0.5, 0.3), 0.6, 80.0),
                    Mat4::IDENTITY,
                ),
            ],
            lights: vec![
                Light::point(Vec3::new(0.5, 1.5, 2.0), Vec3::ONE).unwrap(),
                fill,
            ],
            camera: Some(crate::Camera {
                eye: Vec3::new(0.0, -0.6, 3.0),
                target: Vec3::new(0.0, -0.3, 0.0),
                up: Vec3::Y,
                near: 0.1,
                ..crate::Camera::default()
            }),
        };
        let from_below = crate::Scene {
            objects: vec![
                object(
                    "plane",
                    shapes::plane(4.0, 2),
                    material(Vec3::new(0.6, 0.6, 0.5), 0.5, 20.0),
                    Mat4::IDENTITY,
                ),
                object(
                    "sphere",
                    shapes::uv_sphere(0.4, 16, 8),
                    material(Vec3::new(0.7, 0.5, 0.3), 0.6, 80.0),
                    Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)),
                ),
            ],
            lights: vec![Light::point(Vec3::new(0.5, -2.0, 1.0), Vec3::ONE).unwrap()],
            camera: Some(crate::Camera {
                eye: Vec3::new(0.0, -3.0, 0.5),
                target: Vec3::ZERO,
                up: Vec3::Z,
                ..crate::Camera::default()
            }),
        };
        vec![
            ("mixed", mixed.clone(), false, CullMode::None),
            (
                "mixed, back faces culled",
                mixed.clone(),
                false,
                CullMode::Back,
            ),
            ("mixed, front faces culled", mixed, false, CullMode::Front),
            ("clipped", clipped, false, CullMode::None),
            (
                "from below, two-sided",
                from_below.clone(),
                true,
                CullMode::None,
            ),
            ("from below, one-sided", from_below, false, CullMode::None),
        ]
    }

    /// Renders `scene` by `route` (and, `broken`, the broken forward
    /// facing) at 640 × 480, `encoding`, supersampled `ssaa` times.
    fn by_route(
        scene: &crate::Scene,
        two_sided: bool,
        cull: lucerna_raster::CullMode,
        route: Route,
        broken: bool,
        (encoding, ssaa): (crate::Encoding, u32),
    ) -> crate::Frame {
        FORCED_ROUTE.with(|r| r.set(Some(route)));
        BROKEN_FORWARD_FACING.with(|b| b.set(broken));
        let frame = crate::render(
            scene,
            &crate::RenderOptions {
                width: 640,
                height: 480,
                method: crate::Method::Adaptive,
                two_sided,
                cull,
                encoding,
                ssaa,
                ..crate::RenderOptions::default()
            },
        );
        FORCED_ROUTE.with(|r| r.set(None));
        BROKEN_FORWARD_FACING.with(|b| b.set(false));
        frame
    }

    /// Pixels (of `a`, `b`) whose bytes differ.
    fn differing_pixels(a: &crate::Frame, b: &crate::Frame) -> usize {
        a.pixels
            .iter()
            .zip(&b.pixels)
            .filter(|(p, q)| p != q)
            .count()
    }

    /// The split route gives every pixel the deferred route's bytes:
    /// mixed decisions, clipped triangles, both cull modes, two-sided back
    /// faces, sRGB and linear output, supersampled; and it decides the
    /// same triangles the same way (it may decide a few more: fragments
    /// that are later overdrawn). The negative control: a forward route
    /// that hands back-face rows over as front-facing differs where back
    /// faces of a two-sided draw are in view, so the comparison can fail.
    #[test]
    fn the_split_route_gives_the_deferred_routes_pixels() {
        let mut mixed_counts = [0u64; 3];
        for (name, scene, two_sided, cull) in route_scenes() {
            for output in [(crate::Encoding::Srgb, 1), (crate::Encoding::Linear, 2)] {
                let frame =
                    |route, broken| by_route(&scene, two_sided, cull, route, broken, output);
                let deferred = frame(Route::Deferred, false);
                let d = deferred.adaptive_counts.unwrap();
                if name == "mixed" {
                    mixed_counts = d;
                }
                for route in [Route::Split] {
                    let forward = frame(route, false);
                    assert_eq!(
                        differing_pixels(&deferred, &forward),
                        0,
                        "{name} {output:?} {route:?}: the routes differ"
                    );
                    let f = forward.adaptive_counts.unwrap();
                    for k in 0..3 {
                        assert!(f[k] >= d[k], "{name} {output:?} {route:?}: {d:?} vs {f:?}");
                    }
                    let broken = frame(route, true);
                    let differ = differing_pixels(&deferred, &broken);
                    if two_sided {
                        assert!(
                            differ > 1000,
                            "{name} {output:?} {route:?}: broken differs on {differ}"
                        );
                    } else {
                        // One-sided rows have no back-face lighting to get wrong.
                        assert_eq!(differ, 0, "{name} {output:?} {route:?}");
                    }
                }
            }
        }
        assert!(
            mixed_counts.iter().all(|&n| n >= 10),
            "the mixed scene decides every way: {mixed_counts:?}"
        );
    }

    /// [`Route::of_frame`]: Phong's resolve for tiny triangles, split for
    /// large ones of a one-sided frame, deferred otherwise.
    #[test]
    fn the_route_follows_the_triangle_size() {
        let pixels = 512 * 512;
        for two_sided in [false, true] {
            let large = if two_sided {
                Route::Deferred
            } else {
                Route::Split
            };
            assert_eq!(Route::of_frame(150_000, pixels, two_sided), Route::AllPhong);
            assert_eq!(Route::of_frame(16_000, pixels, two_sided), Route::Deferred);
            assert_eq!(Route::of_frame(9_000, pixels, two_sided), large);
            assert_eq!(Route::of_frame(4_000, pixels, two_sided), large);
            assert_eq!(Route::of_frame(1, pixels, two_sided), large);
        }
    }

    /// The estimate's decisions, kept for the split, are the draw's own:
    /// every route scene (two-sided ones deferred) gives the same bytes with the
    /// estimate's decisions kept as with every triangle decided afresh
    /// (its vertices lit by `lit`, the draw's by `lit_x4`: the same bits).
    /// The negative control: an estimate that lights its vertices with the
    /// normal reversed changes pixels, so the comparison can fail.
    #[test]
    fn the_estimates_decisions_are_the_draws() {
        let mut broken_differ = 0;
        let route = Route::Split;
        for (name, scene, two_sided, cull) in route_scenes() {
            let output = (crate::Encoding::Srgb, 1);
            let frame = |keep: bool, broken: bool| {
                KEEP_ESTIMATE.with(|k| k.set(keep));
                BROKEN_ESTIMATE.with(|b| b.set(broken));
                let frame = by_route(&scene, two_sided, cull, route, false, output);
                KEEP_ESTIMATE.with(|k| k.set(true));
                BROKEN_ESTIMATE.with(|b| b.set(false));
                frame
            };
            let afresh = frame(false, false);
            let kept = frame(true, false);
            assert_eq!(
                differing_pixels(&afresh, &kept),
                0,
                "{name}: the estimate's decisions differ"
            );
            assert_eq!(afresh.adaptive_counts, kept.adaptive_counts, "{name}");
            broken_differ += differing_pixels(&afresh, &frame(true, true));
        }
        assert!(
            broken_differ > 100,
            "the broken estimate differs on {broken_differ}"
        );
    }

    /// [`FrameEstimate::route`]: a size route is kept where enough is
    /// decided flat or Gouraud (or, split, where the per-pixel triangles are
    /// large), else the frame goes to Phong's own resolve.
    #[test]
    fn the_route_follows_the_estimate() {
        let estimate = |area: [f64; 3], phong_triangles: u32| FrameEstimate {
            area,
            phong_triangles,
            decided: Vec::new(),
        };
        // The chart's torus at 512²: 19 % saved, 120-pixel Phong triangles.
        let torus = estimate([3000.0, 0.0, 13000.0], 110);
        assert_eq!(torus.route(Route::Split), Route::AllPhong);
        // Lat-long N = 8: 17 % saved, but 1900-pixel Phong triangles.
        let coarse = estimate([3800.0, 0.0, 19300.0], 10);
        assert_eq!(coarse.route(Route::Split), Route::Split);
        // Lat-long N = 32: 88 % saved.
        let fine = estimate([4000.0, 16200.0, 2700.0], 60);
        assert_eq!(fine.route(Route::Split), Route::Split);
        assert_eq!(fine.route(Route::Deferred), Route::Deferred);
        // The teapot: 52 % saved, deferred by size.
        let teapot = estimate([2200.0, 3200.0, 4900.0], 300);
        assert_eq!(teapot.route(Route::Deferred), Route::AllPhong);
        // Nothing sampled (everything off screen or facing away).
        let nothing = estimate([0.0; 3], 0);
        assert_eq!(nothing.saved_share(), 0.0);
        assert_eq!(nothing.route(Route::Deferred), Route::AllPhong);
        assert_eq!(nothing.route(Route::Split), Route::Split);
    }

    /// A frame the estimate sends to Phong's own resolve is Phong's image,
    /// and its counts are the triangles with a visible pixel, all Phong:
    /// the chart's torus (the accuracy protocol's material, light and
    /// camera: coarse, concave, a sharp highlight) at the chart's 512².
    #[test]
    fn a_frame_that_cannot_gain_is_phongs() {
        use glam::Mat4;
        use lucerna_mesh::shapes;
        let albedo = Vec3::new(1.0, 0.55, 0.3);
        let material = Material::new(
            0.08 * albedo,
            0.7 * albedo,
            Vec3::splat(0.5),
            60.0,
            Vec3::ZERO,
        )
        .unwrap();
        let light = Light::new(
            LightKind::Point {
                position: Vec3::new(2.5, 2.5, 3.0),
                attenuation: Attenuation::new(1.0, 0.09, 0.032).unwrap(),
            },
            Vec3::ONE,
            Vec3::splat(1.6),
            Vec3::splat(1.6),
        )
        .unwrap();
        let scene = crate::Scene {
            objects: vec![crate::Object {
                name: "torus".to_owned(),
                mesh: shapes::torus(0.7, 0.3, 48, 24)
                    .transformed(Mat4::from_rotation_y(0.5) * Mat4::from_rotation_x(1.0)),
                material,
                world_from_object: Mat4::IDENTITY,
            }],
            lights: vec![light],
            camera: Some(crate::Camera {
                eye: Vec3::new(0.0, 0.0, 3.5),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y_degrees: 35.0,
                near: 0.1,
                far: 100.0,
            }),
        };
        let render = |method| {
            crate::render(
                &scene,
                &crate::RenderOptions {
                    width: 512,
                    height: 512,
                    method,
                    ..crate::RenderOptions::default()
                },
            )
        };
        let adaptive = render(crate::Method::Adaptive);
        let phong = render(crate::Method::Phong);
        assert_eq!(differing_pixels(&adaptive, &phong), 0);
        let [flat, gouraud, lit] = adaptive.adaptive_counts.unwrap();
        assert_eq!((flat, gouraud), (0, 0));
        assert!(lit > 500, "{lit}");
        // The negative control: forced to split, the same frame is not
        // Phong's (its flat and Gouraud triangles show).
        FORCED_ROUTE.with(|r| r.set(Some(Route::Split)));
        let split = render(crate::Method::Adaptive);
        FORCED_ROUTE.with(|r| r.set(None));
        let counts = split.adaptive_counts.unwrap();
        assert!(counts[0] + counts[1] > 100, "{counts:?}");
        assert!(differing_pixels(&split, &phong) > 1000);
    }
}
