//! Triangle setup: trivial reject, homogeneous clipping, snapping to 16.8
//! fixed point, culling, depth planes, and binning into screen tiles.

use glam::{DVec4, Vec3, Vec4};

use crate::types::{ClipDepth, CullMode, FrontFace};

/// Sub-pixel bits of the fixed-point window coordinates (D3D11's 16.8).
pub(crate) const SUBPIXEL_BITS: u32 = 8;
/// One pixel in fixed point.
pub(crate) const FIXED_ONE: i32 = 1 << SUBPIXEL_BITS;
/// Half a pixel in fixed point (pixel centres).
pub(crate) const FIXED_HALF: i32 = FIXED_ONE / 2;
/// Largest supported target width and height (see the crate docs for the
/// overflow bound that depends on it).
pub const MAX_TARGET_SIZE: u32 = 1 << 20;
/// How far (in pixels) the guard band reaches beyond each side of the
/// viewport; triangles reaching further are clipped in x / y.
pub const GUARD_BAND_PX: u32 = 1 << 15;
/// Tile width in pixels.
pub(crate) const TILE_W: u32 = 64;
/// Tile height in pixels.
pub(crate) const TILE_H: u32 = 64;
/// Triangles per setup / binning chunk.
pub(crate) const CHUNK: usize = 4096;
/// `Prim::clip` value of an unclipped primitive.
pub(crate) const NO_CLIP: u32 = u32::MAX;
/// `Prim::flags`: the triangle is front facing.
pub(crate) const FLAG_FRONT: u32 = 1;
/// `Prim::flags`: vertices 1 and 2 were swapped to make the area positive.
pub(crate) const FLAG_SWAPPED: u32 = 2;
/// `Prim::flags`: a whole triangle with a clip record only because setup
/// rotated its vertices to start from the smallest depth: the record's
/// barycentrics are unit vectors and its `inv_w` is unset (the rasterizer
/// takes `1 / w` from the triangle's vertices through them).
pub(crate) const FLAG_TRIANGLE_W: u32 = 4;

/// A set-up primitive: a triangle (or a piece of a clipped one) in window
/// space, vertices ordered so that its doubled signed area is positive.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Prim {
    /// Fixed-point (16.8) window x of the three vertices.
    pub x: [i32; 3],
    /// Fixed-point (16.8) window y (down) of the three vertices.
    pub y: [i32; 3],
    /// Window depth at vertex 0. Depth is evaluated as
    /// `z0 + dzdx * dx + dzdy * dy` from vertex 0, so its rounding error is
    /// relative to `z0`; setup rotates the vertices so that vertex 0's depth
    /// is at most twice the smallest (see `emit`).
    pub z0: f32,
    /// Depth change per pixel in x.
    pub dzdx: f32,
    /// Depth change per pixel in y.
    pub dzdy: f32,
    /// Index of the submitted triangle.
    pub triangle: u32,
    /// `FLAG_*` bits.
    pub flags: u32,
    /// Index into the chunk's `ClipInfo` list, or `NO_CLIP`.
    pub clip: u32,
}

/// What a clipped piece needs to map its own barycentrics back to the
/// original triangle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ClipInfo {
    /// Barycentrics (w.r.t. the original triangle) of each piece vertex.
    pub barycentric: [Vec3; 3],
    /// `1 / w` of each piece vertex.
    pub inv_w: [f32; 3],
}

/// `PackedPrim::y0_tag` bit: the record only refers to its full [`Prim`] in
/// [`Chunk::big`] (the index in `offsets[0..2]`).
const PACKED_BIG: i32 = 1;
/// `PackedPrim::x0_tag` bits that hold the primitive's flags.
const PACKED_FLAGS: i32 = (FLAG_FRONT | FLAG_SWAPPED) as i32;

/// The stored form of a [`Prim`] between setup and the tile pass: 32 bytes,
/// aligned to 32, so every record lies in one cache line (48-byte records
/// straddled two every other time, and the tile pass waits on these loads).
///
/// An unclipped, unrotated primitive whose vertices 1 and 2 lie within
/// ±2^15 sub-pixels (128 px) of vertex 0 and whose vertex 0 fits 30 bits
/// (every vertex inside the guard band does) is stored whole: vertex 0 in
/// `x0_tag >> 2` / `y0_tag >> 2`, its `FLAG_FRONT` / `FLAG_SWAPPED` in the
/// two low bits of `x0_tag`, vertices 1 and 2 as `i16` offsets from vertex 0.
/// Any other primitive (clipped, rotated, large) is stored whole in
/// [`Chunk::big`]; its record holds only `PACKED_BIG` and that index.
/// [`unpack`](Self::unpack) gives back the same `Prim`, field for field.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(crate) struct PackedPrim {
    /// `x0 << 2 | flags`.
    x0_tag: i32,
    /// `y0 << 2`, or `PACKED_BIG`.
    y0_tag: i32,
    /// `x1 − x0, y1 − y0, x2 − x0, y2 − y0`; for a big record the index into
    /// [`Chunk::big`], low and high 16 bits.
    offsets: [i16; 4],
    z0: f32,
    dzdx: f32,
    dzdy: f32,
    triangle: u32,
}

impl PackedPrim {
    /// The compact record of `p`, or `None` if it needs the full one.
    #[inline(always)]
    pub(crate) fn small(p: &Prim) -> Option<PackedPrim> {
        Self::small_checked(p, true)
    }

    /// Test builds: a deliberately broken [`small`](Self::small) that packs
    /// the offsets without checking that they fit an `i16`.
    #[cfg(test)]
    pub(crate) fn small_without_range_check(p: &Prim) -> Option<PackedPrim> {
        Self::small_checked(p, false)
    }

    #[inline(always)]
    fn small_checked(p: &Prim, check_range: bool) -> Option<PackedPrim> {
        let d = [
            p.x[1].wrapping_sub(p.x[0]),
            p.y[1].wrapping_sub(p.y[0]),
            p.x[2].wrapping_sub(p.x[0]),
            p.y[2].wrapping_sub(p.y[0]),
        ];
        let fits16 = !check_range || d.iter().all(|&d| i32::from(d as i16) == d);
        let fits30 = |v: i32| (v << 2) >> 2 == v;
        let plain = p.clip == NO_CLIP && p.flags & !(FLAG_FRONT | FLAG_SWAPPED) == 0;
        (plain && fits16 && fits30(p.x[0]) && fits30(p.y[0])).then(|| PackedPrim {
            x0_tag: p.x[0] << 2 | p.flags as i32,
            y0_tag: p.y[0] << 2,
            offsets: d.map(|d| d as i16),
            z0: p.z0,
            dzdx: p.dzdx,
            dzdy: p.dzdy,
            triangle: p.triangle,
        })
    }

    /// The record of a primitive stored whole at `big[index]`.
    #[inline(always)]
    fn big(index: u32, p: &Prim) -> PackedPrim {
        PackedPrim {
            x0_tag: 0,
            y0_tag: PACKED_BIG,
            offsets: [index as u16 as i16, (index >> 16) as u16 as i16, 0, 0],
            z0: p.z0,
            dzdx: p.dzdx,
            dzdy: p.dzdy,
            triangle: p.triangle,
        }
    }

    /// The primitive this record stands for (`big`: its chunk's full records).
    #[inline(always)]
    pub(crate) fn unpack(&self, big: &[Prim]) -> Prim {
        if self.y0_tag & PACKED_BIG != 0 {
            let index = u32::from(self.offsets[0] as u16) | u32::from(self.offsets[1] as u16) << 16;
            return big[index as usize];
        }
        let (x0, y0) = (self.x0_tag >> 2, self.y0_tag >> 2);
        let d = self.offsets.map(i32::from);
        Prim {
            x: [x0, x0 + d[0], x0 + d[2]],
            y: [y0, y0 + d[1], y0 + d[3]],
            z0: self.z0,
            dzdx: self.dzdx,
            dzdy: self.dzdy,
            triangle: self.triangle,
            flags: (self.x0_tag & PACKED_FLAGS) as u32,
            clip: NO_CLIP,
        }
    }
}

/// Where setup stores its primitives: a plain list (test builds) or a
/// chunk's packed records.
pub(crate) trait PrimSink {
    /// Appends one primitive.
    fn push(&mut self, p: Prim);
}

impl PrimSink for Vec<Prim> {
    #[inline(always)]
    fn push(&mut self, p: Prim) {
        Vec::push(self, p);
    }
}

/// A chunk's primitive storage as a [`PrimSink`].
pub(crate) struct PackedSink<'a> {
    /// One record per primitive, in order.
    pub packed: &'a mut Vec<PackedPrim>,
    /// The full records of the primitives that need one.
    pub big: &'a mut Vec<Prim>,
}

impl PrimSink for PackedSink<'_> {
    #[inline(always)]
    fn push(&mut self, p: Prim) {
        match PackedPrim::small(&p) {
            Some(small) => self.packed.push(small),
            None => {
                self.packed.push(PackedPrim::big(self.big.len() as u32, &p));
                self.big.push(p);
            }
        }
    }
}

/// Setup's sink in production: the chunk's records ([`PackedSink`]) and,
/// per record, its bin word ([`Chunk::bins`]), computed while the primitive
/// is still in registers, so that binning never reads the records back.
pub(crate) struct ChunkSink<'a> {
    /// The records.
    pub records: PackedSink<'a>,
    /// One bin word per record, in order.
    pub bins: &'a mut Vec<u32>,
    /// The tile ranges of the records that touch several tiles.
    pub multi: &'a mut Vec<[u16; 4]>,
    /// The target.
    pub viewport: &'a Viewport,
}

impl PrimSink for ChunkSink<'_> {
    #[inline(always)]
    fn push(&mut self, p: Prim) {
        self.bins.push(bin_word(&p, self.viewport, self.multi));
        self.records.push(p);
    }
}

/// [`Chunk::bins`]' word of `p`: its tile when its pixel box lies in one
/// (most small primitives), else `BIN_MULTI | k` with its tile range pushed
/// to `multi` as `multi[k]`, or `BIN_NONE` if it covers no pixel centre.
#[inline(always)]
pub(crate) fn bin_word(p: &Prim, vp: &Viewport, multi: &mut Vec<[u16; 4]>) -> u32 {
    let Some([x0, y0, x1, y1]) = pixel_bounds(p, vp) else {
        return BIN_NONE;
    };
    // One tile when both corners share their tile bits (tiles are powers
    // of two); tile indices are below 2^31 (at most 2^28 tiles).
    const { assert!(TILE_W.is_power_of_two() && TILE_H.is_power_of_two()) };
    if (x0 ^ x1) < TILE_W && (y0 ^ y1) < TILE_H {
        return (y0 / TILE_H) * vp.tiles_x + x0 / TILE_W;
    }
    // Tile range `[r0, r2) × [r1, r3)`.
    let r = [
        (x0 / TILE_W) as u16,
        (y0 / TILE_H) as u16,
        (x1 / TILE_W) as u16 + 1,
        (y1 / TILE_H) as u16 + 1,
    ];
    multi.push(r);
    BIN_MULTI | (multi.len() - 1) as u32
}

/// The target geometry, derived once per draw.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Viewport {
    pub width: u32,
    pub height: u32,
    pub tiles_x: u32,
    pub tiles_y: u32,
    width_f: f32,
    height_f: f32,
    /// Guard band in NDC units: `|x / w| <= guard_x` stays inside.
    guard_x: f32,
    guard_y: f32,
}

impl Viewport {
    /// `None` for an empty or oversized target.
    pub fn new(width: u32, height: u32) -> Option<Viewport> {
        if width == 0 || height == 0 || width > MAX_TARGET_SIZE || height > MAX_TARGET_SIZE {
            return None;
        }
        let band = 2.0 * GUARD_BAND_PX as f32;
        Some(Viewport {
            width,
            height,
            tiles_x: width.div_ceil(TILE_W),
            tiles_y: height.div_ceil(TILE_H),
            width_f: width as f32,
            height_f: height as f32,
            guard_x: 1.0 + band / width as f32,
            guard_y: 1.0 + band / height as f32,
        })
    }

    /// Number of tiles.
    pub fn tile_count(&self) -> usize {
        self.tiles_x as usize * self.tiles_y as usize
    }
}

/// Per-draw state the setup needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SetupState {
    pub viewport: Viewport,
    pub cull: CullMode,
    pub front_face: FrontFace,
    pub clip_depth: ClipDepth,
}

// Outcode bits. The first six are the view volume (trivial reject), the
// rest (with near / far) say that the triangle must be clipped.
const OUT_LEFT: u32 = 1;
const OUT_RIGHT: u32 = 2;
const OUT_BOTTOM: u32 = 4;
const OUT_TOP: u32 = 8;
const OUT_NEAR: u32 = 16;
const OUT_FAR: u32 = 32;
const OUT_GUARD_LEFT: u32 = 64;
const OUT_GUARD_RIGHT: u32 = 128;
const OUT_GUARD_BOTTOM: u32 = 256;
const OUT_GUARD_TOP: u32 = 512;
const OUT_W: u32 = 1024;
const REJECT_MASK: u32 = OUT_LEFT | OUT_RIGHT | OUT_BOTTOM | OUT_TOP | OUT_NEAR | OUT_FAR;
const CLIP_MASK: u32 = OUT_NEAR
    | OUT_FAR
    | OUT_GUARD_LEFT
    | OUT_GUARD_RIGHT
    | OUT_GUARD_BOTTOM
    | OUT_GUARD_TOP
    | OUT_W;

/// The outcode of a finite clip-space position: the comparisons of
/// `outcode_reference` (the one-comparison-at-a-time reference) made four
/// lanes at a time (`movmskps` masks), the same bits.
#[inline(always)]
fn outcode(p: Vec4, s: &SetupState) -> u32 {
    let w = p.w;
    let ww = Vec4::splat(w);
    // Lane bits: 1 = x, 2 = y, 4 = z (the w lane is masked off).
    let below = p.cmplt(-ww).bitmask() & 7;
    let above = p.cmpgt(ww).bitmask() & 7;
    let guard = Vec4::new(s.viewport.guard_x * w, s.viewport.guard_y * w, 0.0, 0.0);
    let guard_below = p.cmplt(-guard).bitmask() & 3;
    let guard_above = p.cmpgt(guard).bitmask() & 3;
    let near = match s.clip_depth {
        ClipDepth::NegativeOneToOne => below & 4 != 0,
        ClipDepth::ZeroToOne => p.z < 0.0,
    };
    (below & 1)
        | (above & 1) << 1
        | (below & 2) << 1
        | (above & 2) << 2
        | u32::from(near) << 4
        | (above & 4) << 3
        | (guard_below & 1) << 6
        | (guard_above & 1) << 7
        | (guard_below & 2) << 7
        | (guard_above & 2) << 8
        | u32::from(w <= 0.0) << 10
}

/// The outcode one comparison at a time (test builds: the reference the
/// four-lane [`outcode`] is compared against).
#[cfg(test)]
pub(crate) fn outcode_reference(p: Vec4, s: &SetupState) -> u32 {
    let w = p.w;
    let gx = s.viewport.guard_x * w;
    let gy = s.viewport.guard_y * w;
    let near = match s.clip_depth {
        ClipDepth::NegativeOneToOne => p.z < -w,
        ClipDepth::ZeroToOne => p.z < 0.0,
    };
    let bits = [
        if p.x < -w { OUT_LEFT } else { 0 },
        if p.x > w { OUT_RIGHT } else { 0 },
        if p.y < -w { OUT_BOTTOM } else { 0 },
        if p.y > w { OUT_TOP } else { 0 },
        if near { OUT_NEAR } else { 0 },
        if p.z > w { OUT_FAR } else { 0 },
        if p.x < -gx { OUT_GUARD_LEFT } else { 0 },
        if p.x > gx { OUT_GUARD_RIGHT } else { 0 },
        if p.y < -gy { OUT_GUARD_BOTTOM } else { 0 },
        if p.y > gy { OUT_GUARD_TOP } else { 0 },
        if w <= 0.0 { OUT_W } else { 0 },
    ];
    bits.iter().fold(0, |a, b| a | b)
}

/// Test builds: the four-lane outcode (the production one).
#[cfg(test)]
pub(crate) fn outcode_fast(p: Vec4, s: &SetupState) -> u32 {
    outcode(p, s)
}

/// `floor(v + 0.5)` without SSE4.1 (`v` is bounded by the guard band).
#[inline(always)]
fn round_to_int(v: f32) -> i32 {
    let s = v + 0.5;
    let t = s as i32;
    t - ((t as f32) > s) as i32
}

/// A vertex in window space: fixed-point x, y and depth.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WindowVertex {
    pub x: i32,
    pub y: i32,
    pub z: f32,
}

/// Perspective division and viewport transform of one vertex with `w > 0`
/// inside the guard band. Every vertex goes through this one function, so a
/// vertex shared by two triangles snaps to the same point in both.
#[inline(always)]
pub(crate) fn project(p: Vec4, s: &SetupState) -> WindowVertex {
    let inv_w = 1.0 / p.w;
    let nx = p.x * inv_w;
    let ny = p.y * inv_w;
    let nz = p.z * inv_w;
    let wx = (nx * 0.5 + 0.5) * s.viewport.width_f;
    let wy = (0.5 - ny * 0.5) * s.viewport.height_f;
    let z = match s.clip_depth {
        ClipDepth::NegativeOneToOne => nz * 0.5 + 0.5,
        ClipDepth::ZeroToOne => nz,
    };
    WindowVertex {
        x: round_to_int(wx * FIXED_ONE as f32),
        y: round_to_int(wy * FIXED_ONE as f32),
        z: z.clamp(0.0, 1.0),
    }
}

/// What happened to one submitted triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Culled, rejected, degenerate or invalid.
    Culled,
    /// Set up without clipping (possibly covering no pixel centre).
    Drawn,
    /// Clipped into zero or more pieces.
    Clipped,
}

/// A vertex after the per-vertex pass: its outcode and, when it needs no
/// clipping, its snapped window position.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ProjectedVertex {
    pub x: i32,
    pub y: i32,
    pub z: f32,
    pub code: u32,
}

impl ProjectedVertex {
    /// A placeholder for buffers that are overwritten before they are read.
    pub(crate) const UNUSED: ProjectedVertex = ProjectedVertex {
        x: 0,
        y: 0,
        z: 0.0,
        code: OUT_NONFINITE,
    };
}

/// Outcode bit of a vertex with a NaN or infinite coordinate.
const OUT_NONFINITE: u32 = 2048;
/// Test builds: the outcode bits of a vertex that is not projected.
#[cfg(test)]
pub(crate) const CLIP_OR_NONFINITE: u32 = CLIP_MASK | OUT_NONFINITE;

/// The per-vertex pass: classify, and project when no clipping is needed.
/// Each vertex is projected once, however many triangles share it.
#[inline]
pub(crate) fn project_vertex(p: Vec4, s: &SetupState) -> ProjectedVertex {
    if !p.is_finite() {
        return ProjectedVertex {
            x: 0,
            y: 0,
            z: 0.0,
            code: OUT_NONFINITE,
        };
    }
    let code = outcode(p, s);
    if code & CLIP_MASK != 0 {
        return ProjectedVertex {
            x: 0,
            y: 0,
            z: 0.0,
            code,
        };
    }
    let v = project(p, s);
    ProjectedVertex {
        x: v.x,
        y: v.y,
        z: v.z,
        code,
    }
}

/// `1.5 · 2^23`: adding it to an `f32` of magnitude below 2^22 rounds that
/// to an integer, which is then the low bits of the sum's representation.
const ROUND_MAGIC: f32 = 12_582_912.0;

/// `floor(v + 0.5)` of four lanes: the value of [`round_to_int`] lane by
/// lane for every lane whose value is inside the guard band (other lanes,
/// possibly NaN or out of range, are discarded by the caller and never
/// panic). Below 2^22 in magnitude (16384 px) by the magic-number rounding
/// (`r = (s + M) − M` is `s` rounded to an integer, `floor(s) = r − (r > s)`,
/// `r`'s integer the difference of the representations), else per lane.
#[inline(always)]
fn round_to_int_x4(v: Vec4) -> [i32; 4] {
    let s = v + Vec4::splat(0.5);
    if s.abs().cmplt(Vec4::splat(4_194_304.0)).all() {
        let biased = s + Vec4::splat(ROUND_MAGIC);
        let below = (biased - Vec4::splat(ROUND_MAGIC)).cmpgt(s).bitmask();
        let b = biased.to_array();
        let magic = ROUND_MAGIC.to_bits() as i32;
        // Explicit lanes: `array::map` closures do not always inline.
        return [
            b[0].to_bits() as i32 - magic - (below & 1) as i32,
            b[1].to_bits() as i32 - magic - ((below >> 1) & 1) as i32,
            b[2].to_bits() as i32 - magic - ((below >> 2) & 1) as i32,
            b[3].to_bits() as i32 - magic - ((below >> 3) & 1) as i32,
        ];
    }
    // Far into the guard band (or a discarded lane): as `round_to_int`,
    // wrapping (a discarded lane may hold `i32::MIN`).
    let lane = |s: f32| {
        let t = s as i32;
        t.wrapping_sub(((t as f32) > s) as i32)
    };
    [lane(s.x), lane(s.y), lane(s.z), lane(s.w)]
}

/// `v.clamp(0.0, 1.0)` of four lanes with `f32::clamp`'s semantics (a lane
/// equal to a bound keeps its own bits, so `-0.0` stays `-0.0`; NaN stays
/// NaN), not `max` / `min` (which return the second operand on ties).
#[inline(always)]
fn clamp_unit_x4(v: Vec4) -> Vec4 {
    let v = Vec4::select(v.cmplt(Vec4::ZERO), Vec4::ZERO, v);
    Vec4::select(v.cmpgt(Vec4::ONE), Vec4::ONE, v)
}

/// `bit` in the lanes of `mask`, as an exact `f32` (the outcode is summed
/// lane by lane in `f32`: distinct powers of two below 2^12, exact).
#[inline(always)]
fn bit_lanes(mask: glam::BVec4A, bit: u32) -> Vec4 {
    Vec4::select(mask, Vec4::splat(bit as f32), Vec4::ZERO)
}

/// [`project_vertex`] of four vertices at once, lanes = vertices: the
/// outcode's comparisons and the projection's arithmetic are the scalar
/// ones lane by lane (IEEE operations, no contraction), so every vertex
/// gets the bits [`project_vertex`] gives it (tested by
/// `tests::outcode::four_vertex_projection_gives_the_scalar_bits`).
#[inline(always)]
fn project_vertex_x4(p: [Vec4; 4], s: &SetupState) -> [ProjectedVertex; 4] {
    project_vertex_x4_with(p, s, clamp_unit_x4)
}

/// [`project_vertex_x4`] with the depth clamp as a parameter (test builds
/// compare a deliberately broken one).
#[inline(always)]
fn project_vertex_x4_with(
    p: [Vec4; 4],
    s: &SetupState,
    clamp_unit: impl Fn(Vec4) -> Vec4,
) -> [ProjectedVertex; 4] {
    let m = glam::Mat4::from_cols(p[0], p[1], p[2], p[3]).transpose();
    let (x, y, z, w) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    let finite = x.is_finite_mask() & y.is_finite_mask() & z.is_finite_mask() & w.is_finite_mask();
    // The comparisons of `outcode`, lane by lane.
    let gx = Vec4::splat(s.viewport.guard_x) * w;
    let gy = Vec4::splat(s.viewport.guard_y) * w;
    let near = match s.clip_depth {
        ClipDepth::NegativeOneToOne => z.cmplt(-w),
        ClipDepth::ZeroToOne => z.cmplt(Vec4::ZERO),
    };
    let code = bit_lanes(x.cmplt(-w), OUT_LEFT)
        + bit_lanes(x.cmpgt(w), OUT_RIGHT)
        + bit_lanes(y.cmplt(-w), OUT_BOTTOM)
        + bit_lanes(y.cmpgt(w), OUT_TOP)
        + bit_lanes(near, OUT_NEAR)
        + bit_lanes(z.cmpgt(w), OUT_FAR)
        + bit_lanes(x.cmplt(-gx), OUT_GUARD_LEFT)
        + bit_lanes(x.cmpgt(gx), OUT_GUARD_RIGHT)
        + bit_lanes(y.cmplt(-gy), OUT_GUARD_BOTTOM)
        + bit_lanes(y.cmpgt(gy), OUT_GUARD_TOP)
        + bit_lanes(w.cmple(Vec4::ZERO), OUT_W);
    // The exact integer sum (below 2^12) as the low bits of `2^23 + code`.
    let code = (Vec4::select(finite, code, Vec4::splat(OUT_NONFINITE as f32))
        + Vec4::splat(8_388_608.0))
    .to_array();
    // The arithmetic of `project`, lane by lane.
    let inv_w = Vec4::ONE / w;
    let (nx, ny, nz) = (x * inv_w, y * inv_w, z * inv_w);
    let wx = (nx * 0.5 + Vec4::splat(0.5)) * s.viewport.width_f;
    let wy = (Vec4::splat(0.5) - ny * 0.5) * s.viewport.height_f;
    let wz = match s.clip_depth {
        ClipDepth::NegativeOneToOne => nz * 0.5 + Vec4::splat(0.5),
        ClipDepth::ZeroToOne => nz,
    };
    let fx = round_to_int_x4(wx * FIXED_ONE as f32);
    let fy = round_to_int_x4(wy * FIXED_ONE as f32);
    let fz = clamp_unit(wz).to_array();
    // Vertices that need clipping (or are not finite) are not projected.
    let lane = |k: usize| {
        let code = code[k].to_bits() - 8_388_608f32.to_bits();
        let keep = code & (CLIP_MASK | OUT_NONFINITE) == 0;
        ProjectedVertex {
            x: if keep { fx[k] } else { 0 },
            y: if keep { fy[k] } else { 0 },
            z: if keep { fz[k] } else { 0.0 },
            code,
        }
    };
    [lane(0), lane(1), lane(2), lane(3)]
}

/// The per-vertex pass over `out.len()` vertices starting at `first`:
/// [`project_vertex`] of each, four at a time ([`project_vertex_x4`]), the
/// tail one at a time.
#[inline]
pub(crate) fn project_vertices(
    first: u32,
    out: &mut [ProjectedVertex],
    position: &impl Fn(u32) -> Vec4,
    s: &SetupState,
) {
    let mut quads = out.chunks_exact_mut(4);
    let mut i = first;
    for quad in &mut quads {
        let p = [
            position(i),
            position(i + 1),
            position(i + 2),
            position(i + 3),
        ];
        quad.copy_from_slice(&project_vertex_x4(p, s));
        i += 4;
    }
    for v in quads.into_remainder() {
        *v = project_vertex(position(i), s);
        i += 1;
    }
}

/// Test builds: [`project_vertex_x4`] (the production per-vertex pass).
#[cfg(test)]
pub(crate) fn project_vertex_fast(p: [Vec4; 4], s: &SetupState) -> [ProjectedVertex; 4] {
    project_vertex_x4(p, s)
}

/// Test builds: a deliberately broken [`project_vertex_x4`] whose depth
/// clamp is `max(0).min(1)` (SSE `maxps` returns its second operand on
/// ties, so `-0.0` becomes `+0.0`).
#[cfg(test)]
pub(crate) fn project_vertex_max_min_clamp(p: [Vec4; 4], s: &SetupState) -> [ProjectedVertex; 4] {
    project_vertex_x4_with(p, s, |v| v.max(Vec4::ZERO).min(Vec4::ONE))
}

/// [`setup_triangle_into`] a plain list (test builds).
#[cfg(test)]
pub(crate) fn setup_triangle(
    s: &SetupState,
    triangle: u32,
    idx: [u32; 3],
    projected: &[ProjectedVertex],
    position: &impl Fn(u32) -> Vec4,
    prims: &mut Vec<Prim>,
    clips: &mut Vec<ClipInfo>,
) -> Outcome {
    setup_triangle_into(s, triangle, idx, projected, position, prims, clips)
}

/// Sets up one triangle (indices already checked), appending its
/// primitive(s) to `prims` (and clip records to `clips`).
#[inline(always)]
pub(crate) fn setup_triangle_into(
    s: &SetupState,
    triangle: u32,
    idx: [u32; 3],
    projected: &[ProjectedVertex],
    position: &impl Fn(u32) -> Vec4,
    prims: &mut impl PrimSink,
    clips: &mut Vec<ClipInfo>,
) -> Outcome {
    let v = idx.map(|i| projected[i as usize]);
    let any = v[0].code | v[1].code | v[2].code;
    if any & OUT_NONFINITE != 0 || v[0].code & v[1].code & v[2].code & REJECT_MASK != 0 {
        return Outcome::Culled;
    }
    if any & CLIP_MASK == 0 {
        let w = v.map(|v| WindowVertex {
            x: v.x,
            y: v.y,
            z: v.z,
        });
        return if emit(s, triangle, w, None, prims, clips) {
            Outcome::Drawn
        } else {
            Outcome::Culled
        };
    }
    clip_triangle(s, triangle, idx.map(position), any, prims, clips);
    Outcome::Clipped
}

/// A polygon vertex during clipping: position and barycentrics w.r.t. the
/// original triangle, in f64.
#[derive(Clone, Copy, Debug)]
struct ClipVert {
    p: DVec4,
    b: glam::DVec3,
    /// Index 0..3 of an original vertex, so that it is projected from its
    /// exact f32 input.
    original: Option<usize>,
}

fn plane_distance(plane: u32, p: DVec4, s: &SetupState) -> f64 {
    let gx = s.viewport.guard_x as f64;
    let gy = s.viewport.guard_y as f64;
    match plane {
        OUT_NEAR => match s.clip_depth {
            ClipDepth::NegativeOneToOne => p.z + p.w,
            ClipDepth::ZeroToOne => p.z,
        },
        OUT_FAR => p.w - p.z,
        OUT_GUARD_LEFT => p.x + gx * p.w,
        OUT_GUARD_RIGHT => gx * p.w - p.x,
        OUT_GUARD_BOTTOM => p.y + gy * p.w,
        _ => gy * p.w - p.y,
    }
}

fn clip_triangle(
    s: &SetupState,
    triangle: u32,
    p: [Vec4; 3],
    union: u32,
    prims: &mut impl PrimSink,
    clips: &mut Vec<ClipInfo>,
) {
    const MAX: usize = 16;
    let mut poly = [ClipVert {
        p: DVec4::ZERO,
        b: glam::DVec3::ZERO,
        original: None,
    }; MAX];
    let mut next = poly;
    let mut n = 3;
    for i in 0..3 {
        poly[i] = ClipVert {
            p: p[i].as_dvec4(),
            b: glam::DVec3::AXES[i],
            original: Some(i),
        };
    }
    let mut planes = union
        & (OUT_NEAR
            | OUT_FAR
            | OUT_GUARD_LEFT
            | OUT_GUARD_RIGHT
            | OUT_GUARD_BOTTOM
            | OUT_GUARD_TOP);
    if union & OUT_W != 0 {
        // w <= 0 somewhere: near and far together bound w >= 0.
        planes |= OUT_NEAR | OUT_FAR;
    }
    for plane in [
        OUT_NEAR,
        OUT_FAR,
        OUT_GUARD_LEFT,
        OUT_GUARD_RIGHT,
        OUT_GUARD_BOTTOM,
        OUT_GUARD_TOP,
    ] {
        if planes & plane == 0 {
            continue;
        }
        let mut m = 0;
        for i in 0..n {
            let a = poly[i];
            let b = poly[(i + 1) % n];
            let da = plane_distance(plane, a.p, s);
            let db = plane_distance(plane, b.p, s);
            let a_in = da >= 0.0;
            let b_in = db >= 0.0;
            if a_in {
                next[m] = a;
                m += 1;
            }
            if a_in != b_in {
                // Always interpolate from the inside vertex, so an edge
                // shared by two triangles is cut at the same point in both.
                let (inside, outside, di, dout) =
                    if a_in { (a, b, da, db) } else { (b, a, db, da) };
                let t = di / (di - dout);
                next[m] = ClipVert {
                    p: inside.p + (outside.p - inside.p) * t,
                    b: inside.b + (outside.b - inside.b) * t,
                    original: None,
                };
                m += 1;
            }
        }
        n = m;
        std::mem::swap(&mut poly, &mut next);
        if n < 3 {
            return;
        }
    }
    let mut verts = [WindowVertex { x: 0, y: 0, z: 0.0 }; MAX];
    let mut inv_w = [0.0f32; MAX];
    let mut bary = [Vec3::ZERO; MAX];
    for i in 0..n {
        let v = poly[i];
        let pos = match v.original {
            Some(k) => p[k],
            None => v.p.as_vec4(),
        };
        if !(pos.is_finite() && pos.w > 0.0) {
            return;
        }
        verts[i] = project(pos, s);
        inv_w[i] = 1.0 / pos.w;
        bary[i] = v.b.as_vec3();
    }
    for i in 1..n - 1 {
        let idx = [0, i, i + 1];
        let info = ClipInfo {
            barycentric: idx.map(|k| bary[k]),
            inv_w: idx.map(|k| inv_w[k]),
        };
        emit(s, triangle, idx.map(|k| verts[k]), Some(info), prims, clips);
    }
}

/// Rotates a primitive's vertices (and its clip record, making one with
/// unit-vector barycentrics for a whole triangle) so that the vertex of the
/// smallest depth becomes vertex 0. The rotation keeps the winding and the
/// directed edges, so coverage is unchanged; the clip record maps the
/// barycentrics back to the original triangle (exactly, for unit vectors).
/// Rare (a vertex 0 more than twice as deep as another).
#[inline(always)]
fn rotate_to_smallest_depth(
    mut v: [WindowVertex; 3],
    clip: Option<ClipInfo>,
    mut flags: u32,
) -> ([WindowVertex; 3], Option<ClipInfo>, u32) {
    let r = if v[2].z < v[1].z { 2 } else { 1 };
    v.rotate_left(r);
    let mut info = clip.unwrap_or_else(|| {
        // Prim vertex k is original vertex k, or 0, 2, 1 when swapped.
        let order = if flags & FLAG_SWAPPED != 0 {
            [0, 2, 1]
        } else {
            [0, 1, 2]
        };
        flags = (flags & !FLAG_SWAPPED) | FLAG_TRIANGLE_W;
        ClipInfo {
            barycentric: order.map(|k| Vec3::AXES[k]),
            // Taken from the triangle's vertices (`FLAG_TRIANGLE_W`).
            inv_w: [0.0; 3],
        }
    });
    info.barycentric.rotate_left(r);
    info.inv_w.rotate_left(r);
    (v, Some(info), flags)
}

#[cfg(test)]
thread_local! {
    /// Test builds: while `Some`, `emit` appends the window vertices of every
    /// primitive it stores, in the order before the rotation to the smallest
    /// depth (the session-3 order), on this thread.
    pub(crate) static EMITTED: std::cell::RefCell<Option<Vec<[WindowVertex; 3]>>> =
        const { std::cell::RefCell::new(None) };
}

/// Culls, orders and stores one window-space primitive; `false` if it was
/// culled or degenerate.
#[inline(always)]
fn emit(
    s: &SetupState,
    triangle: u32,
    mut v: [WindowVertex; 3],
    clip: Option<ClipInfo>,
    prims: &mut impl PrimSink,
    clips: &mut Vec<ClipInfo>,
) -> bool {
    let e1x = (v[1].x - v[0].x) as i64;
    let e1y = (v[1].y - v[0].y) as i64;
    let e2x = (v[2].x - v[0].x) as i64;
    let e2y = (v[2].y - v[0].y) as i64;
    let area2 = e1x * e2y - e1y * e2x;
    if area2 == 0 {
        return false;
    }
    // Window y points down, so counter-clockwise in NDC (y up) has a
    // negative window-space area.
    let ccw = area2 < 0;
    let front = match s.front_face {
        FrontFace::CounterClockwise => ccw,
        FrontFace::Clockwise => !ccw,
    };
    match s.cull {
        CullMode::None => {}
        CullMode::Back => {
            if !front {
                return false;
            }
        }
        CullMode::Front => {
            if front {
                return false;
            }
        }
    }
    let mut flags = if front { FLAG_FRONT } else { 0 };
    let mut clip = clip;
    if area2 < 0 {
        v.swap(1, 2);
        match &mut clip {
            Some(info) => {
                info.barycentric.swap(1, 2);
                info.inv_w.swap(1, 2);
            }
            None => flags |= FLAG_SWAPPED,
        }
    }
    #[cfg(test)]
    EMITTED.with(|e| {
        if let Some(list) = e.borrow_mut().as_mut() {
            list.push(v);
        }
    });
    // The depth plane is evaluated from vertex 0 with an error relative to
    // its depth: where that is more than twice another vertex's, start from
    // the vertex of the smallest depth instead (with reversed-Z, a
    // near-clipped floor piece has vertices at depth 1 up to 2^15 px
    // off-screen and pixels at depth 1e-3). Most primitives (under standard
    // depth nearly all) keep their order and their bits. Depths are in
    // [0, 1], so this is `z0 > 2 min(z0, z1, z2)`.
    let z_min12 = if v[2].z < v[1].z { v[2].z } else { v[1].z };
    if v[0].z > 2.0 * z_min12 {
        push_rotated(triangle, v, area2, clip, flags, prims, clips);
    } else {
        push_prim(triangle, v, area2, clip, flags, prims, clips);
    }
    true
}

/// [`push_prim`] after [`rotate_to_smallest_depth`] (rare: out of line).
#[cold]
#[inline(never)]
fn push_rotated(
    triangle: u32,
    v: [WindowVertex; 3],
    area2: i64,
    clip: Option<ClipInfo>,
    flags: u32,
    prims: &mut impl PrimSink,
    clips: &mut Vec<ClipInfo>,
) {
    let (v, clip, flags) = rotate_to_smallest_depth(v, clip, flags);
    push_prim(triangle, v, area2, clip, flags, prims, clips);
}

/// Stores one ordered primitive (`area2` its doubled signed area) with its
/// depth plane relative to vertex 0, and its clip record.
#[inline(always)]
fn push_prim(
    triangle: u32,
    v: [WindowVertex; 3],
    area2: i64,
    clip: Option<ClipInfo>,
    flags: u32,
    prims: &mut impl PrimSink,
    clips: &mut Vec<ClipInfo>,
) {
    let area2 = area2.unsigned_abs() as f64;
    // Depth plane relative to vertex 0, in pixels.
    let scale = 1.0 / FIXED_ONE as f64;
    let (dx1, dy1) = (
        (v[1].x - v[0].x) as f64 * scale,
        (v[1].y - v[0].y) as f64 * scale,
    );
    let (dx2, dy2) = (
        (v[2].x - v[0].x) as f64 * scale,
        (v[2].y - v[0].y) as f64 * scale,
    );
    let det = area2 * scale * scale;
    let dz1 = (v[1].z - v[0].z) as f64;
    let dz2 = (v[2].z - v[0].z) as f64;
    let dzdx = ((dz1 * dy2 - dz2 * dy1) / det) as f32;
    let dzdy = ((dz2 * dx1 - dz1 * dx2) / det) as f32;
    let clip_index = match clip {
        Some(info) => {
            clips.push(info);
            (clips.len() - 1) as u32
        }
        None => NO_CLIP,
    };
    prims.push(Prim {
        x: [v[0].x, v[1].x, v[2].x],
        y: [v[0].y, v[1].y, v[2].y],
        z0: v[0].z,
        dzdx,
        dzdy,
        triangle,
        flags,
        clip: clip_index,
    });
}

/// Inclusive pixel bounds `[x0, x1] × [y0, y1]` of the pixel centres a
/// primitive can cover, clamped to the viewport; `None` if empty.
#[inline(always)]
pub(crate) fn pixel_bounds(p: &Prim, vp: &Viewport) -> Option<[u32; 4]> {
    let min_x = p.x[0].min(p.x[1]).min(p.x[2]);
    let max_x = p.x[0].max(p.x[1]).max(p.x[2]);
    let min_y = p.y[0].min(p.y[1]).min(p.y[2]);
    let max_y = p.y[0].max(p.y[1]).max(p.y[2]);
    // Centre of pixel i is i * 256 + 128: first i with centre >= min.
    let x0 = ((min_x - FIXED_HALF + FIXED_ONE - 1) >> SUBPIXEL_BITS).max(0);
    let x1 = ((max_x - FIXED_HALF) >> SUBPIXEL_BITS).min(vp.width as i32 - 1);
    let y0 = ((min_y - FIXED_HALF + FIXED_ONE - 1) >> SUBPIXEL_BITS).max(0);
    let y1 = ((max_y - FIXED_HALF) >> SUBPIXEL_BITS).min(vp.height as i32 - 1);
    (x0 <= x1 && y0 <= y1).then_some([x0 as u32, y0 as u32, x1 as u32, y1 as u32])
}

/// The primitives of one chunk of submitted triangles, binned into tiles in
/// submission order.
#[derive(Debug, Default)]
pub(crate) struct Chunk {
    /// One record per primitive, in setup order (see [`Chunk::prim`]).
    pub prims: Vec<PackedPrim>,
    /// The full records of the primitives a [`PackedPrim`] cannot hold.
    pub big: Vec<Prim>,
    pub clips: Vec<ClipInfo>,
    /// `items[offsets[t]..offsets[t + 1]]` are the prims touching tile `t`.
    pub offsets: Vec<u32>,
    pub items: Vec<u32>,
    pub culled: u64,
    pub clipped: u64,
    /// Binning scratch, filled by setup ([`ChunkSink`]): per prim its tile
    /// (one-tile prims, the vast majority of small ones), or `BIN_MULTI | k` for the tile range
    /// `multi[k]`, or `BIN_NONE`; the ranges `[x0, x1) × [y0, y1)` (as
    /// `[x0, y0, x1, y1]`) of the prims touching several tiles; fill cursors.
    bins: Vec<u32>,
    multi: Vec<[u16; 4]>,
    cursor: Vec<u32>,
}

impl Chunk {
    /// Primitive `i` of the chunk (an index from `items`).
    #[inline(always)]
    pub fn prim(&self, i: u32) -> Prim {
        self.prims[i as usize].unpack(&self.big)
    }
}

/// Sets up and bins one chunk of triangles into `chunk`, reusing its
/// allocations.
pub(crate) fn build_chunk(
    chunk: &mut Chunk,
    s: &SetupState,
    first_triangle: usize,
    triangles: &[[u32; 3]],
    projected: &[ProjectedVertex],
    position: &impl Fn(u32) -> Vec4,
) {
    chunk.prims.clear();
    chunk.big.clear();
    chunk.clips.clear();
    chunk.bins.clear();
    chunk.multi.clear();
    chunk.culled = 0;
    chunk.clipped = 0;
    let n = projected.len();
    for (k, &tri) in triangles.iter().enumerate() {
        if !tri.iter().all(|&i| (i as usize) < n) {
            chunk.culled += 1;
            continue;
        }
        let id = (first_triangle + k) as u32;
        let mut sink = ChunkSink {
            records: PackedSink {
                packed: &mut chunk.prims,
                big: &mut chunk.big,
            },
            bins: &mut chunk.bins,
            multi: &mut chunk.multi,
            viewport: &s.viewport,
        };
        match setup_triangle_into(s, id, tri, projected, position, &mut sink, &mut chunk.clips) {
            Outcome::Culled => chunk.culled += 1,
            Outcome::Drawn => {}
            Outcome::Clipped => chunk.clipped += 1,
        }
    }
    bin_chunk(chunk, &s.viewport);
}

/// [`Chunk::bins`] tag of a prim whose tile range is in [`Chunk::multi`].
const BIN_MULTI: u32 = 1 << 31;
/// [`Chunk::bins`] value of a prim that covers no pixel centre.
const BIN_NONE: u32 = u32::MAX;

/// Counting sort of a chunk's prims into tiles (stable: submission order),
/// from the bin words setup left in [`Chunk::bins`]. Consecutive primitives
/// of a mesh mostly share a tile, so both passes work in runs of one tile,
/// keeping the run's count (or fill cursor) in a register instead of a
/// load-increment-store chain through memory per primitive.
fn bin_chunk(chunk: &mut Chunk, vp: &Viewport) {
    bin_chunk_with(chunk, vp, true);
}

/// [`bin_chunk`]; `store_run_cursor: false` is a deliberately broken variant
/// (test builds) that does not store a run's fill cursor back before a
/// multi-tile primitive (which then overwrites the run's slots).
#[inline(always)]
fn bin_chunk_with(chunk: &mut Chunk, vp: &Viewport, store_run_cursor: bool) {
    let tiles = vp.tile_count();
    let tx = vp.tiles_x as usize;
    let Chunk {
        offsets,
        items,
        bins,
        multi,
        cursor,
        ..
    } = chunk;
    offsets.clear();
    offsets.resize(tiles + 1, 0);
    // Counts, per run of one-tile primitives in the same tile.
    let (mut run_tile, mut run) = (BIN_NONE, 0u32);
    for &bin in bins.iter() {
        if bin == run_tile {
            run += 1;
            continue;
        }
        if run_tile != BIN_NONE {
            offsets[run_tile as usize + 1] += run;
        }
        if bin & BIN_MULTI == 0 {
            (run_tile, run) = (bin, 1);
            continue;
        }
        run_tile = BIN_NONE;
        if bin == BIN_NONE {
            continue;
        }
        let r = multi[(bin & !BIN_MULTI) as usize];
        for ty in r[1]..r[3] {
            for t in r[0]..r[2] {
                offsets[ty as usize * tx + t as usize + 1] += 1;
            }
        }
    }
    if run_tile != BIN_NONE {
        offsets[run_tile as usize + 1] += run;
    }
    for t in 0..tiles {
        offsets[t + 1] += offsets[t];
    }
    let total = offsets[tiles] as usize;
    cursor.clear();
    cursor.extend_from_slice(&offsets[..tiles]);
    // Every slot in `..total` is written exactly once below (a counting
    // sort), so stale values from the previous draw need no clearing.
    items.resize(total, 0);
    // Fills, the run's cursor in `slot` (stored back when the run ends).
    let (mut run_tile, mut slot) = (BIN_NONE, 0u32);
    for (i, &bin) in bins.iter().enumerate() {
        if bin & BIN_MULTI == 0 {
            if bin != run_tile {
                if run_tile != BIN_NONE {
                    cursor[run_tile as usize] = slot;
                }
                run_tile = bin;
                slot = cursor[bin as usize];
            }
            items[slot as usize] = i as u32;
            slot += 1;
            continue;
        }
        if bin == BIN_NONE {
            continue;
        }
        // A multi-tile primitive may touch the run's tile: store its cursor.
        if run_tile != BIN_NONE {
            if store_run_cursor {
                cursor[run_tile as usize] = slot;
            }
            run_tile = BIN_NONE;
        }
        let r = multi[(bin & !BIN_MULTI) as usize];
        for ty in r[1]..r[3] {
            for t in r[0]..r[2] {
                let slot = &mut cursor[ty as usize * tx + t as usize];
                items[*slot as usize] = i as u32;
                *slot += 1;
            }
        }
    }
}

/// Test builds: the session-6 binning the run form replaces (the bin words
/// computed here from the unpacked records, counts and fills one primitive
/// at a time), into `offsets` and `items`.
#[cfg(test)]
pub(crate) fn bin_chunk_reference(chunk: &Chunk, vp: &Viewport) -> (Vec<u32>, Vec<u32>) {
    let tiles = vp.tile_count();
    let tx = vp.tiles_x as usize;
    let mut multi = Vec::new();
    let bins: Vec<u32> = chunk
        .prims
        .iter()
        .map(|p| bin_word(&p.unpack(&chunk.big), vp, &mut multi))
        .collect();
    let tiles_of = |bin: u32| -> Vec<usize> {
        if bin == BIN_NONE {
            return Vec::new();
        }
        if bin & BIN_MULTI == 0 {
            return vec![bin as usize];
        }
        let r: [u16; 4] = multi[(bin & !BIN_MULTI) as usize];
        let mut out = Vec::new();
        for ty in r[1]..r[3] {
            for t in r[0]..r[2] {
                out.push(ty as usize * tx + t as usize);
            }
        }
        out
    };
    let mut offsets = vec![0u32; tiles + 1];
    for &bin in &bins {
        for t in tiles_of(bin) {
            offsets[t + 1] += 1;
        }
    }
    for t in 0..tiles {
        offsets[t + 1] += offsets[t];
    }
    let mut cursor = offsets[..tiles].to_vec();
    let mut items = vec![0u32; offsets[tiles] as usize];
    for (i, &bin) in bins.iter().enumerate() {
        for t in tiles_of(bin) {
            items[cursor[t] as usize] = i as u32;
            cursor[t] += 1;
        }
    }
    (offsets, items)
}

/// Test builds: re-bins `chunk` (after [`build_chunk`]) with the production
/// run form, or with the broken one that loses a run's cursor.
#[cfg(test)]
pub(crate) fn rebin_chunk(chunk: &mut Chunk, vp: &Viewport, broken: bool) {
    bin_chunk_with(chunk, vp, !broken);
}
