//! Edge functions and the per-tile rasterization loops.

use glam::{BVec4A, Vec3, Vec4};

use crate::setup::{
    ClipInfo, FIXED_HALF, FIXED_ONE, FLAG_FRONT, FLAG_SWAPPED, FLAG_TRIANGLE_W, NO_CLIP, Prim,
    SUBPIXEL_BITS, TILE_H, TILE_W, Viewport,
};
use crate::types::Interpolation;

/// The tie-breaking rule for samples exactly on an edge. Production code
/// only has the top-left rule; the broken alternatives exist in test builds
/// so that the watertightness tests can prove they detect cracks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum EdgeRule {
    /// D3D / Vulkan top-left rule (antisymmetric: watertight).
    #[default]
    TopLeft,
    /// `E >= 0` on every edge: shared edges are hit twice.
    #[cfg(test)]
    Inclusive,
    /// `E > 0` on every edge: shared edges are hit by nobody.
    #[cfg(test)]
    Strict,
    /// Top-left, but each edge function evaluated in full per sample in
    /// wrapping i32: overflows once triangles exceed about 181 px.
    #[cfg(test)]
    I32FullEvaluation,
    /// The production rule with every primitive walked sample by sample
    /// (no 8×8 blocks, no 8-lane rows): the reference the fast paths are
    /// compared against.
    #[cfg(test)]
    TopLeftPerSample,
}

/// The three edge functions of a primitive, `E_i(p) = a_i p.x + b_i p.y + c_i`
/// in 16.8 fixed point; `E_i` is the edge opposite vertex `i`, positive inside.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Edges {
    pub a: [i64; 3],
    pub b: [i64; 3],
    pub c: [i64; 3],
    /// Subtracted before the `>= 0` test: 0 on top-left edges, 1 elsewhere.
    pub bias: [i64; 3],
    /// Whether the doubled area `E_0 + E_1 + E_2` (the same at every point)
    /// is below 2^31: then every edge value at a covered sample (each in
    /// `[0, area]`) fits an `i32`.
    pub small: bool,
}

impl Edges {
    /// Sets up the edge functions. With |coordinates| < 2^29 (guard band),
    /// |a|, |b| < 2^30, |c| < 2^60 and every evaluation below stays < 2^62.
    #[inline(always)]
    pub fn new(p: &Prim, rule: EdgeRule) -> Edges {
        let mut e = Edges {
            a: [0; 3],
            b: [0; 3],
            c: [0; 3],
            bias: [0; 3],
            small: false,
        };
        for (i, (s, t)) in [(1usize, 2usize), (2, 0), (0, 1)].into_iter().enumerate() {
            let (sx, sy) = (p.x[s] as i64, p.y[s] as i64);
            let (tx, ty) = (p.x[t] as i64, p.y[t] as i64);
            let a = sy - ty;
            let b = tx - sx;
            e.a[i] = a;
            e.b[i] = b;
            e.c[i] = -(a * sx + b * sy);
            let top_left = is_top_left(a, b);
            e.bias[i] = match rule {
                EdgeRule::TopLeft => (!top_left) as i64,
                #[cfg(test)]
                EdgeRule::Inclusive => 0,
                #[cfg(test)]
                EdgeRule::Strict => 1,
                #[cfg(test)]
                EdgeRule::I32FullEvaluation | EdgeRule::TopLeftPerSample => (!top_left) as i64,
            };
        }
        e.small = e.c[0] + e.c[1] + e.c[2] < 1 << 31;
        e
    }

    /// The (unbiased) edge values at the centre of pixel `(x, y)`.
    #[inline(always)]
    pub fn at_pixel(&self, x: u32, y: u32) -> [i64; 3] {
        let px = ((x as i64) << SUBPIXEL_BITS) + FIXED_HALF as i64;
        let py = ((y as i64) << SUBPIXEL_BITS) + FIXED_HALF as i64;
        [0, 1, 2].map(|i| self.a[i] * px + self.b[i] * py + self.c[i])
    }
}

/// Whether the edge with `E = a·x + b·y + c` (positive inside) is a top or
/// left edge, `a > 0 || (a == 0 && b > 0)`, as the sign of one integer: with
/// |a|, |b| < 2^30 (guard band), `a·2^31 + b` has the sign of `a`, or of `b`
/// where `a = 0` (two instructions fewer per edge than the comparisons).
#[inline(always)]
pub(crate) fn is_top_left(a: i64, b: i64) -> bool {
    (a << 31) + b > 0
}

/// Test builds: the comparisons [`is_top_left`] replaces, and a deliberately
/// broken key (`a` weighted by 2^20 only, below the range of `b`).
#[cfg(test)]
pub(crate) fn is_top_left_reference(a: i64, b: i64, broken: bool) -> bool {
    if broken {
        (a << 20) + b > 0
    } else {
        a > 0 || (a == 0 && b > 0)
    }
}

/// Pixels per tile.
pub(crate) const TILE_PIXELS: usize = (TILE_W * TILE_H) as usize;

/// The part of the target one tile covers: `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TileRect {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

/// The pixels of `p`'s bounding box inside the tile `rect` (`[x0, y0, x1, y1]`,
/// inclusive; `None` if none): `setup::pixel_bounds` clipped to `rect` in one
/// step. A tile lies inside the viewport, so the viewport clamp is implied.
#[inline(always)]
pub(crate) fn pixel_bounds_in(p: &Prim, rect: &TileRect) -> Option<[u32; 4]> {
    pixel_bounds_in_checked(p, rect, true)
}

/// Test builds: a deliberately broken [`pixel_bounds_in`] that rounds the
/// box's low corner down instead of up (it takes in pixels whose centre
/// lies outside the box).
#[cfg(test)]
pub(crate) fn pixel_bounds_in_broken(p: &Prim, rect: &TileRect) -> Option<[u32; 4]> {
    pixel_bounds_in_checked(p, rect, false)
}

#[inline(always)]
fn pixel_bounds_in_checked(p: &Prim, rect: &TileRect, round_up: bool) -> Option<[u32; 4]> {
    let min_x = p.x[0].min(p.x[1]).min(p.x[2]);
    let max_x = p.x[0].max(p.x[1]).max(p.x[2]);
    let min_y = p.y[0].min(p.y[1]).min(p.y[2]);
    let max_y = p.y[0].max(p.y[1]).max(p.y[2]);
    let up = if round_up { FIXED_ONE - 1 } else { 0 };
    // The same roundings as `pixel_bounds`.
    let x0 = ((min_x - FIXED_HALF + up) >> SUBPIXEL_BITS).max(rect.x0 as i32);
    let x1 = ((max_x - FIXED_HALF) >> SUBPIXEL_BITS).min(rect.x1 as i32 - 1);
    let y0 = ((min_y - FIXED_HALF + up) >> SUBPIXEL_BITS).max(rect.y0 as i32);
    let y1 = ((max_y - FIXED_HALF) >> SUBPIXEL_BITS).min(rect.y1 as i32 - 1);
    (x0 <= x1 && y0 <= y1).then_some([x0 as u32, y0 as u32, x1 as u32, y1 as u32])
}

/// Window depth of a primitive at the centre of pixel `(x, y)`: a pure
/// function of the primitive and the pixel (independent of tiling).
#[inline(always)]
fn depth_at_row(p: &Prim, y: u32) -> f32 {
    let py = ((y as i32) << SUBPIXEL_BITS) + FIXED_HALF;
    p.z0 + p.dzdy * ((py - p.y[0]) as f32 * (1.0 / 256.0))
}

#[inline(always)]
fn depth_in_row(p: &Prim, row: f32, x: u32) -> f32 {
    let px = ((x as i32) << SUBPIXEL_BITS) + FIXED_HALF;
    (row + p.dzdx * ((px - p.x[0]) as f32 * (1.0 / 256.0))).clamp(0.0, 1.0)
}

/// A depth comparison known at compile time, so the per-sample loops carry
/// no branch on the mode (see [`with_depth_test!`]).
pub(crate) trait DepthFn {
    fn passes(depth: f32, stored: f32) -> bool;
    /// [`passes`](Self::passes) on four lanes (the same IEEE comparison).
    fn passes4(depth: Vec4, stored: Vec4) -> BVec4A;
    /// Whether `depth` is strictly worse than `bound`, a [`BlockBounds`]
    /// entry (false for NaN): then it passes against no stored depth the
    /// bound covers, not even as an equal depth with an earlier rank.
    fn beyond(depth: f32, bound: f32) -> bool;
}

macro_rules! depth_fns {
    ($($name:ident => $op:tt $cmp:ident, $worse:tt),*) => {$(
        pub(crate) struct $name;
        impl DepthFn for $name {
            #[inline(always)]
            fn passes(depth: f32, stored: f32) -> bool {
                depth $op stored
            }
            #[inline(always)]
            fn passes4(depth: Vec4, stored: Vec4) -> BVec4A {
                depth.$cmp(stored)
            }
            #[inline(always)]
            fn beyond(depth: f32, bound: f32) -> bool {
                depth $worse bound
            }
        }
    )*};
}
depth_fns!(
    DepthLess => < cmplt, >,
    DepthLessEqual => <= cmple, >,
    DepthGreater => > cmpgt, <,
    DepthGreaterEqual => >= cmpge, <
);

/// `DepthTest::Always`.
pub(crate) struct DepthAlways;
impl DepthFn for DepthAlways {
    #[inline(always)]
    fn passes(_depth: f32, _stored: f32) -> bool {
        true
    }
    #[inline(always)]
    fn passes4(_depth: Vec4, _stored: Vec4) -> BVec4A {
        BVec4A::splat(true)
    }
    #[inline(always)]
    fn beyond(_depth: f32, _bound: f32) -> bool {
        false
    }
}

/// `popcount` of a lane mask (the baseline x86-64 target has no `popcnt`).
#[inline(always)]
pub(crate) fn lane_count(mask: u8) -> u32 {
    const COUNTS: [u8; 256] = {
        let mut t = [0u8; 256];
        let mut i = 0;
        while i < 256 {
            t[i] = (i as u8).count_ones() as u8;
            i += 1;
        }
        t
    };
    u32::from(COUNTS[mask as usize])
}

/// Runs `$body` with `$t` bound to the [`DepthFn`] type of a [`DepthTest`](crate::DepthTest).
macro_rules! with_depth_test {
    ($test:expr, $t:ident => $body:expr) => {
        match $test {
            DepthTest::Less => {
                type $t = $crate::raster::DepthLess;
                $body
            }
            DepthTest::LessEqual => {
                type $t = $crate::raster::DepthLessEqual;
                $body
            }
            DepthTest::Greater => {
                type $t = $crate::raster::DepthGreater;
                $body
            }
            DepthTest::GreaterEqual => {
                type $t = $crate::raster::DepthGreaterEqual;
                $body
            }
            DepthTest::Always => {
                type $t = $crate::raster::DepthAlways;
                $body
            }
        }
    };
}
pub(crate) use with_depth_test;

/// Side of the square blocks tested for trivial accept / reject.
const BLOCK: u32 = 8;

/// What [`raster_prim`] hands its fragments to.
///
/// `sample(index_in_tile, x, y, depth, edges)`: one covered sample that
/// passed the depth test, `edges` the exact (unbiased) edge values at the
/// sample, i.e. the same integers as [`Edges::at_pixel`] (so callers need not
/// re-evaluate them); returns whether the fragment was kept (its depth is
/// then written).
///
/// `row(...)`: up to 8 such samples of one aligned 8-pixel row segment at
/// once (`mask` bit `k` = pixel `x + k`); returns the mask of kept lanes.
/// The default calls `sample` per lane in lane order.
pub(crate) trait Visit {
    fn sample(&mut self, idx: usize, x: u32, y: u32, z: f32, edges: [i64; 3]) -> bool;

    #[inline(always)]
    fn row(&mut self, r: &RowSamples) -> u8 {
        let mut kept = 0u8;
        for k in 0..8 {
            if r.mask & (1 << k) != 0
                && self.sample(r.idx + k, r.x + k as u32, r.y, r.z[k], r.edges(k))
            {
                kept |= 1 << k;
            }
        }
        kept
    }
}

impl<F: FnMut(usize, u32, u32, f32, [i64; 3]) -> bool> Visit for F {
    #[inline(always)]
    fn sample(&mut self, idx: usize, x: u32, y: u32, z: f32, edges: [i64; 3]) -> bool {
        self(idx, x, y, z, edges)
    }
}

/// One aligned row segment of 8 samples handed to [`Visit::row`].
pub(crate) struct RowSamples {
    /// Tile index of lane 0.
    pub idx: usize,
    /// Pixel of lane 0.
    pub x: u32,
    pub y: u32,
    /// Lanes that are covered, inside the target and past the depth test.
    pub mask: u8,
    /// Depth of every lane.
    pub z: [f32; 8],
    /// Exact (unbiased) edge values at lane 0, and their step per lane.
    pub edges0: [i64; 3],
    pub lane_step: [i64; 3],
}

impl RowSamples {
    /// The exact edge values at lane `k`.
    #[inline(always)]
    pub fn edges(&self, k: usize) -> [i64; 3] {
        [0, 1, 2].map(|i| self.edges0[i] + self.lane_step[i] * k as i64)
    }

    /// The edge values of every lane as `f32`, `[edge][half]` with lanes
    /// `4·half .. 4·half + 4` in one [`Vec4`]: exactly `E as f32` at every
    /// lane in `mask` (other lanes: unspecified). `small`
    /// ([`Edges::small`]): covered lanes' values fit an `i32`, so the lanes
    /// are stepped in wrapping `i32` (exact where it matters) and converted
    /// four at a time; otherwise one `i64` at a time.
    #[inline(always)]
    pub fn edge_lanes_f32(&self, small: bool) -> [[Vec4; 2]; 3] {
        let mut out = [[Vec4::ZERO; 2]; 3];
        for (i, lanes) in out.iter_mut().enumerate() {
            if small {
                let e0 = self.edges0[i] as i32;
                let step = self.lane_step[i] as i32;
                *lanes = i32_lanes_f32(e0, step);
            } else {
                let (e0, step) = (self.edges0[i], self.lane_step[i]);
                let lane = |k: i64| (e0 + step * k) as f32;
                *lanes = [
                    Vec4::new(lane(0), lane(1), lane(2), lane(3)),
                    Vec4::new(lane(4), lane(5), lane(6), lane(7)),
                ];
            }
        }
        out
    }
}

/// `e0 + k·step` (wrapping `i32`) as `f32` for lanes `k = 0..8`, four lanes
/// per operation: the same rounding as `as f32` per lane.
#[inline(always)]
fn i32_lanes_f32(e0: i32, step: i32) -> [Vec4; 2] {
    let mut lanes = [0i32; 8];
    for (k, v) in lanes.iter_mut().enumerate() {
        *v = e0.wrapping_add(step.wrapping_mul(k as i32));
    }
    let mut f = [0.0f32; 8];
    for k in 0..8 {
        f[k] = lanes[k] as f32;
    }
    [Vec4::from_slice(&f[..4]), Vec4::from_slice(&f[4..])]
}

/// The per-sample visitor of the small-box walks ([`partial`], [`tiny`]):
/// a closure handing each covered sample to [`visit_sample`] (a macro, so
/// that it inlines into every walk exactly as written).
macro_rules! sample_visitor {
    ($t:ty, $f:ty, $p:expr, $rect:expr, $depth:expr, $depth_write:expr, $ranked:ident, $on_pass:ident) => {
        |x: u32, y: u32, row_depth: f32, row: usize, edges: [i64; 3]| {
            visit_sample::<$t, $f>(
                $p,
                $rect,
                $depth,
                $depth_write,
                $ranked.as_mut(),
                &mut $on_pass,
                x,
                y,
                row_depth,
                row,
                edges,
            )
        }
    };
}

/// Rasterizes one primitive into one tile: every covered sample whose depth
/// passes `test` against `depth` calls `on_pass(index_in_tile, x, y, depth, edges)`;
/// if that returns `true` and `depth_write` is set, the depth is stored.
///
/// Small primitives walk their bounding box; larger ones walk 8×8 blocks,
/// rejecting blocks outside an edge and skipping the edge tests in blocks
/// fully inside (edge functions are affine, so their extremes over a block
/// are at its corners). Both paths evaluate the same exact integers.
#[inline(always)]
pub(crate) fn raster_prim<T: DepthFn, F: Visit>(
    p: &Prim,
    e: &Edges,
    rect: &TileRect,
    vp: &Viewport,
    rule: EdgeRule,
    depth: &mut [f32],
    depth_write: bool,
    mut ranked: Option<Ranked<'_>>,
    mut on_pass: F,
) {
    // `rect` lies inside the viewport: the box clipped to it alone is the
    // box clipped to both.
    let _ = vp;
    let Some([x0, y0, x1, y1]) = pixel_bounds_in(p, rect) else {
        return;
    };
    #[cfg(test)]
    if rule == EdgeRule::I32FullEvaluation {
        raster_prim_i32::<T, F>(p, rect, [x0, y0, x1, y1], e, depth, depth_write, on_pass);
        return;
    }
    #[cfg(test)]
    let rule_per_sample = rule == EdgeRule::TopLeftPerSample;
    #[cfg(not(test))]
    let rule_per_sample = {
        let _ = rule;
        false
    };
    if rule_per_sample || (x1 - x0 + 1) * (y1 - y0 + 1) <= BLOCK * BLOCK {
        // With bounds, the caller has already asked [`skips_whole`] (the
        // box's corners bound its samples' depths as a block's do).
        let mut visit = sample_visitor!(T, F, p, rect, depth, depth_write, ranked, on_pass);
        partial(e, [x0, y0, x1, y1], p, rect, &mut visit);
        return;
    }
    // Blocks are aligned to the 8×8 grid of the tile (so every block is a
    // full 8 lanes wide, handed over as rows); lanes outside the bounding
    // box are rejected by the exact edge tests (a sample outside the box is
    // outside the triangle), lanes beyond the target's right edge by
    // `inside`.
    let lane_step = e.a.map(|a| a << SUBPIXEL_BITS);
    let mut lane_offsets = [[0i64; 8]; 3];
    for i in 0..3 {
        for k in 0..8 {
            lane_offsets[i][k] = lane_step[i] * k as i64;
        }
    }
    let bounds = ranked.as_ref().and_then(|r| r.bounds);
    let mut by = y0;
    while by <= y1 {
        let bye = (by - by % BLOCK + BLOCK - 1).min(y1);
        // Depth at the block row's first and last pixel row (only read
        // with bounds).
        let (row_lo, row_hi) = match bounds {
            Some(_) => (depth_at_row(p, by), depth_at_row(p, bye)),
            None => (0.0, 0.0),
        };
        let mut bx = x0 - x0 % BLOCK;
        while bx <= x1 {
            let bxe = bx + BLOCK - 1;
            if let Some(bounds) = bounds {
                // The primitive's sample depths over the block are at least
                // (`Less`) the least of its four corners' (see
                // [`BlockBounds`]): all beyond the bound, no sample passes.
                let z = corner_depths(p, (row_lo, row_hi), bx, bxe);
                if bounds.skips::<T>(rect, bx, by, z) {
                    bx += BLOCK;
                    continue;
                }
            }
            let corners = [
                e.at_pixel(bx, by),
                e.at_pixel(bxe, by),
                e.at_pixel(bx, bye),
                e.at_pixel(bxe, bye),
            ];
            let mut reject = false;
            let mut accept = true;
            // Edges negative somewhere in the block: only these are tested
            // per lane (an edge >= 0 at every corner is >= 0 everywhere).
            let mut crossing = [false; 3];
            for i in 0..3 {
                let lo = corners[0][i]
                    .min(corners[1][i])
                    .min(corners[2][i])
                    .min(corners[3][i])
                    - e.bias[i];
                let hi = corners[0][i]
                    .max(corners[1][i])
                    .max(corners[2][i])
                    .max(corners[3][i])
                    - e.bias[i];
                reject |= hi < 0;
                accept &= lo >= 0;
                crossing[i] = lo < 0;
            }
            if !reject {
                let inside: u8 = if bx + BLOCK <= rect.x1 {
                    0xff
                } else {
                    ((1u32 << (rect.x1 - bx)) - 1) as u8
                };
                // Coverage, depth and test as arrays of 8 lanes (exact
                // integers; depth by the formula of `depth_in_row`, so the
                // same bits as the scalar paths).
                let mut start = corners[0];
                for i in 0..3 {
                    start[i] -= e.bias[i];
                }
                for y in by..=bye {
                    let covered: u8 = if accept {
                        inside
                    } else {
                        let mut m = inside;
                        for i in 0..3 {
                            if crossing[i] {
                                let mut lanes = 0u8;
                                for k in 0..8 {
                                    lanes |= u8::from(start[i] + lane_offsets[i][k] >= 0) << k;
                                }
                                m &= lanes;
                            }
                        }
                        m
                    };
                    if covered != 0 {
                        let row = ((y - rect.y0) * TILE_W + (bx - rect.x0)) as usize
                            & (TILE_PIXELS - 1)
                            & !7;
                        row8::<T, F>(
                            p,
                            covered,
                            bx,
                            y,
                            row,
                            depth,
                            depth_write,
                            ranked.as_mut(),
                            &mut on_pass,
                            [0, 1, 2].map(|i| start[i] + e.bias[i]),
                            lane_step,
                        );
                    }
                    for i in 0..3 {
                        start[i] += e.b[i] << SUBPIXEL_BITS;
                    }
                }
            }
            bx += BLOCK;
        }
        by = bye + 1;
    }
}

/// Eight aligned samples of one row (`row` = tile index of the first).
#[inline(always)]
fn row8<T: DepthFn, F: Visit>(
    p: &Prim,
    covered: u8,
    x: u32,
    y: u32,
    row: usize,
    depth: &mut [f32],
    depth_write: bool,
    ranked: Option<&mut Ranked<'_>>,
    on_pass: &mut F,
    edges0: [i64; 3],
    lane_step: [i64; 3],
) {
    let row_depth = depth_at_row(p, y);
    let px0 = ((x as i32) << SUBPIXEL_BITS) + FIXED_HALF - p.x[0];
    let mut z = [0.0f32; 8];
    for (k, z) in z.iter_mut().enumerate() {
        *z = (row_depth + p.dzdx * ((px0 + k as i32 * FIXED_ONE) as f32 * (1.0 / 256.0)))
            .clamp(0.0, 1.0);
    }
    let stored: &mut [f32; 8] = (&mut depth[row..row + 8]).try_into().expect("8 lanes");
    let (z_lo, z_hi) = (Vec4::from_slice(&z[..4]), Vec4::from_slice(&z[4..]));
    let (s_lo, s_hi) = (
        Vec4::from_slice(&stored[..4]),
        Vec4::from_slice(&stored[4..]),
    );
    let mut lo = T::passes4(z_lo, s_lo);
    let mut hi = T::passes4(z_hi, s_hi);
    if let Some(r) = &ranked
        && r.ties
    {
        // Ties go to the earlier submission (see [`Ranked`]).
        let ranks = &r.ranks[row..row + 8];
        let rank = Vec4::splat(r.rank);
        let earlier = |stored: Vec4| {
            #[cfg(test)]
            if r.later_ties_win {
                return rank.cmpgt(stored);
            }
            rank.cmplt(stored)
        };
        lo |= z_lo.cmpeq(s_lo) & earlier(Vec4::from_slice(&ranks[..4]));
        hi |= z_hi.cmpeq(s_hi) & earlier(Vec4::from_slice(&ranks[4..]));
    }
    let mask = (lo.bitmask() | hi.bitmask() << 4) as u8 & covered;
    if mask == 0 {
        return;
    }
    let kept = on_pass.row(&RowSamples {
        idx: row,
        x,
        y,
        mask,
        z,
        edges0,
        lane_step,
    });
    if depth_write {
        if kept == 0xff {
            *stored = z;
            if let Some(r) = ranked {
                r.ranks[row..row + 8].fill(r.rank);
            }
            return;
        }
        // A partly kept row: the kept lanes' new values, the others' old
        // bits, four lanes per select (no branch per lane).
        let (keep_lo, keep_hi) = (lane_mask(kept), lane_mask(kept >> 4));
        Vec4::select(keep_lo, z_lo, s_lo).write_to_slice(&mut stored[..4]);
        Vec4::select(keep_hi, z_hi, s_hi).write_to_slice(&mut stored[4..]);
        if let Some(r) = ranked {
            let ranks = &mut r.ranks[row..row + 8];
            let rank = Vec4::splat(r.rank);
            let old = (Vec4::from_slice(&ranks[..4]), Vec4::from_slice(&ranks[4..]));
            Vec4::select(keep_lo, rank, old.0).write_to_slice(&mut ranks[..4]);
            Vec4::select(keep_hi, rank, old.1).write_to_slice(&mut ranks[4..]);
        }
    }
}

/// Lane `k` of [`lane_mask`]`(bits)` is 1.0 where bit `k` of `bits` (of
/// the low four) is set, else 0.0.
const LANE_MASKS: [Vec4; 16] = {
    let mut masks = [Vec4::ZERO; 16];
    let mut bits = 0;
    while bits < 16 {
        let lane = [0.0, 1.0];
        masks[bits] = Vec4::new(
            lane[bits & 1],
            lane[(bits >> 1) & 1],
            lane[(bits >> 2) & 1],
            lane[(bits >> 3) & 1],
        );
        bits += 1;
    }
    masks
};

/// The low four bits of `bits` as a lane mask (lane `k`: bit `k`): one
/// table load and one compare.
#[inline(always)]
fn lane_mask(bits: u8) -> BVec4A {
    LANE_MASKS[usize::from(bits & 15)].cmpeq(Vec4::ONE)
}

/// The tile's submission ranks, for drawing its primitives out of
/// submission order with the result of drawing them in order.
///
/// With a strict test (`Less`, `Greater`) and depth writes, the fragment
/// that ends up in a pixel is the first in submission order among those
/// with the best depth: a later fragment with an equal depth fails (`z < z`
/// is false), and an earlier one that was equal to the final depth would
/// have made every later one at that depth fail. So with each stored depth
/// kept with the rank of its fragment, the test "better depth, or an equal
/// depth and an earlier rank" keeps exactly that fragment whatever the
/// order the fragments come in (NaN depths pass neither). Ranks start at
/// 1; 0 marks the clear value, which no fragment ties with (a fragment
/// equal to the clear depth fails `Less` and `Greater`).
pub(crate) struct Ranked<'a> {
    /// The rank of the fragment whose depth is stored, per tile pixel
    /// (exact in `f32`: the caller keeps ranks below 2^24).
    pub ranks: &'a mut [f32],
    /// The rank of the primitive being drawn.
    pub rank: f32,
    /// Whether a stored rank may be later than [`rank`](Self::rank), so
    /// that a tie in depth can pass. `false` while a tile's front faces are
    /// drawn (first, in submission order): every stored rank is then 0 or an
    /// earlier front face's, a tie never passes, and the rows skip the rank
    /// comparison (the ranks are still stored for the back faces).
    pub ties: bool,
    /// Bounds on the tile's stored depths that hold until the end of the
    /// tile (the back-face pass of an `ORDER_FREE` draw): 8×8 blocks the
    /// primitive lies beyond are skipped.
    pub bounds: Option<&'a BlockBounds>,
    /// Test builds: ties in depth go to the later submission instead (the
    /// broken variant `tests::reorder` must catch; a field of the
    /// rasterizer, not a global, so tests running at the same time never
    /// see it).
    #[cfg(test)]
    pub later_ties_win: bool,
}

/// The primitive's depths at the corner samples `x0`, `x1` of the two
/// pixel rows whose [`depth_at_row`] values are `rows` (low row first):
/// bounds on its depth over the rectangle between them (see
/// [`BlockBounds`]).
#[inline(always)]
fn corner_depths(p: &Prim, (row_lo, row_hi): (f32, f32), x0: u32, x1: u32) -> [f32; 4] {
    [
        depth_in_row(p, row_lo, x0),
        depth_in_row(p, row_lo, x1),
        depth_in_row(p, row_hi, x0),
        depth_in_row(p, row_hi, x1),
    ]
}

/// Per aligned 8×8 block of a tile, a bound on every depth stored in it:
/// the largest for `Less` / `LessEqual`, the smallest for `Greater` /
/// `GreaterEqual`, taken when the tile's remaining primitives can only
/// move stored depths inside it (with depth writes, a passing fragment
/// replaces a stored depth by a better or equal one).
///
/// A primitive's depth at a sample is `clamp(fl(fl(z0 + fl(dzdy·dy)) +
/// fl(dzdx·dx)))` with exact `dx`, `dy` (`depth_in_row`): every step is
/// monotonic in its operands, so over a block its least (greatest) value
/// is at one of the block's four corner samples, computed by the same
/// formula. A block whose four corner depths are all strictly beyond its
/// bound holds no sample that passes the strict test or ties a stored
/// depth: skipping it changes no fragment, depth or rank.
pub(crate) struct BlockBounds {
    bound: [f32; 64],
    #[cfg(test)]
    variant: BoundsVariant,
}

/// Test builds: [`BlockBounds`] as built, never skipping (the reference),
/// and two deliberately wrong skips `tests::bounds` must catch.
#[cfg(test)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BoundsVariant {
    Sound,
    Off,
    /// Skips where the corners merely fail the test (equal depths too).
    SkipTies,
    /// Skips on the first corner alone.
    OneCorner,
    /// Skips a small primitive's box on the bound of its first block alone.
    FirstBlock,
}

impl BlockBounds {
    /// The bounds of a tile-local `depth` buffer ([`TILE_W`] wide);
    /// `least`: the smallest (`Greater`), else the largest depth per block.
    /// NaN depths never pass a strict test, so never get stored; the clear
    /// value may be NaN, and then nothing passes and no block is skipped
    /// (`beyond` is false against NaN).
    pub fn new(depth: &[f32], least: bool) -> BlockBounds {
        let mut bounds = [0.0f32; 64];
        for (b, bound) in bounds.iter_mut().enumerate() {
            let first = (b / 8) * 8 * TILE_W as usize + (b % 8) * 8;
            let rows = &depth[first..first + 7 * TILE_W as usize + 8];
            let mut acc = Vec4::from_slice(&rows[..4]);
            for r in 0..8 {
                let row = &rows[r * TILE_W as usize..][..8];
                let (lo, hi) = (Vec4::from_slice(&row[..4]), Vec4::from_slice(&row[4..]));
                acc = if least {
                    acc.min(lo).min(hi)
                } else {
                    acc.max(lo).max(hi)
                };
            }
            *bound = if least {
                acc.min_element()
            } else {
                acc.max_element()
            };
        }
        BlockBounds {
            bound: bounds,
            #[cfg(test)]
            variant: BoundsVariant::Sound,
        }
    }

    /// Test builds: the same bounds, skipping as `variant` says.
    #[cfg(test)]
    pub fn with_variant(mut self, variant: BoundsVariant) -> BlockBounds {
        self.variant = variant;
        self
    }

    /// Whether the block of the tile `rect` holding pixel `(x, y)` can be
    /// skipped by a primitive with depths `z` at the block's four corner
    /// samples.
    #[inline(always)]
    fn skips<T: DepthFn>(&self, rect: &TileRect, x: u32, y: u32, z: [f32; 4]) -> bool {
        let bound = self.bound[(((y - rect.y0) / 8) * 8 + (x - rect.x0) / 8) as usize & 63];
        self.beyond::<T>(z, bound)
    }

    /// Whether a primitive with depths `z` at the corners of its box
    /// `[x0, y0, x1, y1]` (inside the tile `rect`) lies beyond the bound of
    /// every block the box touches.
    #[inline(always)]
    fn skips_box<T: DepthFn>(
        &self,
        rect: &TileRect,
        [x0, y0, x1, y1]: [u32; 4],
        z: [f32; 4],
    ) -> bool {
        let (bx0, bx1) = ((x0 - rect.x0) / 8, (x1 - rect.x0) / 8);
        #[cfg(test)]
        if self.variant == BoundsVariant::FirstBlock {
            let first = ((y0 - rect.y0) / 8 * 8 + bx0) as usize & 63;
            return self.beyond::<T>(z, self.bound[first]);
        }
        for by in (y0 - rect.y0) / 8..=(y1 - rect.y0) / 8 {
            for bx in bx0..=bx1 {
                if !self.beyond::<T>(z, self.bound[(by * 8 + bx) as usize & 63]) {
                    return false;
                }
            }
        }
        true
    }

    /// Whether the corner depths `z` skip a block with bound `bound`.
    #[inline(always)]
    fn beyond<T: DepthFn>(&self, z: [f32; 4], bound: f32) -> bool {
        #[cfg(test)]
        match self.variant {
            BoundsVariant::Sound | BoundsVariant::FirstBlock => {}
            BoundsVariant::Off => return false,
            BoundsVariant::SkipTies => return z.iter().all(|&z| !T::passes(z, bound)),
            BoundsVariant::OneCorner => return T::beyond(z[0], bound),
        }
        T::beyond(z[0], bound)
            && T::beyond(z[1], bound)
            && T::beyond(z[2], bound)
            && T::beyond(z[3], bound)
    }
}

/// Whether `p` can skip the tile `rect` whole against `bounds` (see
/// [`BlockBounds`]): its pixel box in the tile is empty, or the box's four
/// corner depths lie beyond the bound of every block the box touches (the
/// box's corners bound its samples' depths as a block's corners do). Asked
/// before anything else is set up for the primitive (its [`Edges`], its
/// vertices), so a back face hidden behind the front faces costs only
/// this; where it is `false`, [`raster_prim`] still skips block by block.
#[inline(always)]
pub(crate) fn skips_whole<T: DepthFn>(p: &Prim, rect: &TileRect, bounds: &BlockBounds) -> bool {
    let Some(b @ [x0, y0, x1, y1]) = pixel_bounds_in(p, rect) else {
        return true;
    };
    let rows = (depth_at_row(p, y0), depth_at_row(p, y1));
    bounds.skips_box::<T>(rect, b, corner_depths(p, rows, x0, x1))
}

/// Depth test and fragment hand-off of one covered sample.
#[inline(always)]
fn visit_sample<T: DepthFn, F: Visit>(
    p: &Prim,
    rect: &TileRect,
    depth: &mut [f32],
    depth_write: bool,
    ranked: Option<&mut Ranked<'_>>,
    on_pass: &mut F,
    x: u32,
    y: u32,
    row_depth: f32,
    row: usize,
    edges: [i64; 3],
) {
    let z = depth_in_row(p, row_depth, x);
    let idx = (row + (x - rect.x0) as usize) & (TILE_PIXELS - 1);
    let passes = match &ranked {
        None => T::passes(z, depth[idx]),
        Some(r) => {
            let stored_rank = r.ranks[idx & (TILE_PIXELS - 1)];
            #[cfg(test)]
            let earlier = if r.later_ties_win {
                r.rank > stored_rank
            } else {
                r.rank < stored_rank
            };
            #[cfg(not(test))]
            let earlier = r.rank < stored_rank;
            T::passes(z, depth[idx]) || (z == depth[idx] && earlier)
        }
    };
    if passes && on_pass.sample(idx, x, y, z, edges) && depth_write {
        depth[idx] = z;
        if let Some(r) = ranked {
            r.ranks[idx & (TILE_PIXELS - 1)] = r.rank;
        }
    }
}

/// [`raster_prim`] for a caller that has not set up the primitive's
/// [`Edges`] (depth-only and visibility passes): a box of at most 64
/// samples of a primitive [`tiny_is_exact`] accepts is walked by [`tiny`],
/// which needs none (the same samples and values as [`partial`]); anything
/// else gets its edges and goes to [`raster_prim`].
#[inline(always)]
pub(crate) fn raster_prim_lazy<T: DepthFn, F: Visit>(
    p: &Prim,
    rect: &TileRect,
    vp: &Viewport,
    rule: EdgeRule,
    depth: &mut [f32],
    depth_write: bool,
    mut ranked: Option<Ranked<'_>>,
    mut on_pass: F,
) {
    // Test builds: the reference walks take their own paths.
    #[cfg(test)]
    let reference_rule = matches!(
        rule,
        EdgeRule::TopLeftPerSample | EdgeRule::I32FullEvaluation
    );
    #[cfg(not(test))]
    let reference_rule = false;
    if !reference_rule
        && let Some(bounds @ [x0, y0, x1, y1]) = pixel_bounds_in(p, rect)
        && (x1 - x0 + 1) * (y1 - y0 + 1) <= BLOCK * BLOCK
        && tiny_is_exact(p, TINY_EXACT_AREA)
    {
        let mut visit = sample_visitor!(T, F, p, rect, depth, depth_write, ranked, on_pass);
        tiny(p, bounds, rect, rule, &mut visit);
        return;
    }
    let e = Edges::new(p, rule);
    raster_prim::<T, F>(p, &e, rect, vp, rule, depth, depth_write, ranked, on_pass);
}

/// The bound of [`tiny_is_exact`]: `W·H < 2^23` (sub-pixel units).
pub(crate) const TINY_EXACT_AREA: u64 = 1 << 23;

/// Whether [`tiny`] evaluates `p`'s edge functions exactly: with `W`, `H`
/// the extents of its vertices (sub-pixels), every edge value at a sample
/// inside its box is `u_s·v_t − u_t·v_s` for vertex offsets `|u| ≤ W`,
/// `|v| ≤ H` from the sample, so each product and the value stay within
/// `2·W·H`; below `2^24` all of them are integers an `f32` holds exactly
/// (and so is every step, the difference of two such values). `limit`:
/// [`TINY_EXACT_AREA`] (test builds also pass a wrong one).
#[inline(always)]
pub(crate) fn tiny_is_exact(p: &Prim, limit: u64) -> bool {
    let w = p.x[0].max(p.x[1]).max(p.x[2]) - p.x[0].min(p.x[1]).min(p.x[2]);
    let h = p.y[0].max(p.y[1]).max(p.y[2]) - p.y[0].min(p.y[1]).min(p.y[2]);
    (w as u64) * (h as u64) < limit
}

/// [`partial`] for a primitive [`tiny_is_exact`] accepts, without the
/// primitive's [`Edges`]: the three edge values as the lanes of one `Vec4`
/// (exact integers, see there), set up from the vertices relative to the
/// box's first sample, stepped by one add per sample and tested by one
/// compare. The same samples, in the same order, with the same exact edge
/// values as [`partial`] (tested: `tests::tiny`).
#[inline(always)]
pub(crate) fn tiny(
    p: &Prim,
    bounds: [u32; 4],
    rect: &TileRect,
    rule: EdgeRule,
    visit: &mut impl FnMut(u32, u32, f32, usize, [i64; 3]),
) {
    tiny_with::<false>(p, bounds, rect, rule, visit);
}

/// Test builds: a deliberately broken [`tiny`] that sets its lanes up from
/// the vertices' absolute positions (`E(0, 0) + a·x + b·y` in `f32`, far
/// beyond `2^24`) instead of relative to the box's first sample.
#[cfg(test)]
pub(crate) fn tiny_absolute(
    p: &Prim,
    bounds: [u32; 4],
    rect: &TileRect,
    rule: EdgeRule,
    visit: &mut impl FnMut(u32, u32, f32, usize, [i64; 3]),
) {
    tiny_with::<true>(p, bounds, rect, rule, visit);
}

#[inline(always)]
fn tiny_with<const ABSOLUTE: bool>(
    p: &Prim,
    [x0, y0, x1, y1]: [u32; 4],
    rect: &TileRect,
    rule: EdgeRule,
    visit: &mut impl FnMut(u32, u32, f32, usize, [i64; 3]),
) {
    let px = ((x0 as i32) << SUBPIXEL_BITS) + FIXED_HALF;
    let py = ((y0 as i32) << SUBPIXEL_BITS) + FIXED_HALF;
    let (ox, oy) = if ABSOLUTE { (0, 0) } else { (px, py) };
    let u = [p.x[0] - ox, p.x[1] - ox, p.x[2] - ox];
    let v = [p.y[0] - oy, p.y[1] - oy, p.y[2] - oy];
    // Lane `i`: edge `i` (opposite vertex `i`) from vertex `s = i + 1` to
    // `t = i + 2` (mod 3); the fourth lane stays 0 and always passes.
    let lanes = |a: i32, b: i32, c: i32| Vec4::new(a as f32, b as f32, c as f32, 0.0);
    let (us, ut) = (lanes(u[1], u[2], u[0]), lanes(u[2], u[0], u[1]));
    let (vs, vt) = (lanes(v[1], v[2], v[0]), lanes(v[2], v[0], v[1]));
    // `E_i = a_i (x − s_x) + b_i (y − s_y)` with `a_i = s_y − t_y`,
    // `b_i = t_x − s_x`, at the first sample.
    let mut start = us * vt - ut * vs;
    let (a, b) = (vs - vt, ut - us);
    let (step_x, step_y) = (a * FIXED_ONE as f32, b * FIXED_ONE as f32);
    if ABSOLUTE {
        start += a * px as f32 + b * py as f32;
    }
    // The edge rule's bias as the smallest passing value (values are
    // integers: `E − bias ≥ 0` is `E ≥ bias`).
    let top_left = a.cmpgt(Vec4::ZERO) | (a.cmpeq(Vec4::ZERO) & b.cmpgt(Vec4::ZERO));
    let not_top_left = Vec4::select(top_left, Vec4::ZERO, Vec4::new(1.0, 1.0, 1.0, 0.0));
    let bias = match rule {
        EdgeRule::TopLeft => not_top_left,
        #[cfg(test)]
        EdgeRule::Inclusive => Vec4::ZERO,
        #[cfg(test)]
        EdgeRule::Strict => Vec4::new(1.0, 1.0, 1.0, 0.0),
        #[cfg(test)]
        EdgeRule::I32FullEvaluation | EdgeRule::TopLeftPerSample => not_top_left,
    };
    for y in y0..y1 + 1 {
        let mut ev = start;
        let row_depth = depth_at_row(p, y);
        let row = ((y - rect.y0) * TILE_W) as usize;
        for x in x0..x1 + 1 {
            if ev.cmpge(bias).all() {
                visit(
                    x,
                    y,
                    row_depth,
                    row,
                    [ev.x as i64, ev.y as i64, ev.z as i64],
                );
            }
            ev += step_x;
        }
        start += step_y;
    }
}

/// Samples in `[x0, x1] × [y0, y1]` with per-sample edge tests (exact
/// incremental integer stepping).
#[inline(always)]
pub(crate) fn partial(
    e: &Edges,
    [x0, y0, x1, y1]: [u32; 4],
    p: &Prim,
    rect: &TileRect,
    visit: &mut impl FnMut(u32, u32, f32, usize, [i64; 3]),
) {
    let step = [0, 1, 2].map(|i| e.a[i] << SUBPIXEL_BITS);
    let step_y = [0, 1, 2].map(|i| e.b[i] << SUBPIXEL_BITS);
    let mut start = e.at_pixel(x0, y0);
    for i in 0..3 {
        start[i] -= e.bias[i];
    }
    for y in y0..=y1 {
        let mut ev = start;
        let row_depth = depth_at_row(p, y);
        let row = ((y - rect.y0) * TILE_W) as usize;
        for x in x0..=x1 {
            if (ev[0] | ev[1] | ev[2]) >= 0 {
                visit(x, y, row_depth, row, [0, 1, 2].map(|i| ev[i] + e.bias[i]));
            }
            for i in 0..3 {
                ev[i] += step[i];
            }
        }
        for i in 0..3 {
            start[i] += step_y[i];
        }
    }
}

/// The broken i32 evaluator (test builds only): each sample's edge function
/// evaluated in full, relative to the edge's first vertex, in wrapping i32.
#[cfg(test)]
fn raster_prim_i32<T: DepthFn, F: Visit>(
    p: &Prim,
    rect: &TileRect,
    [x0, y0, x1, y1]: [u32; 4],
    e: &Edges,
    depth: &mut [f32],
    depth_write: bool,
    mut on_pass: F,
) {
    for y in y0..=y1 {
        for x in x0..=x1 {
            let px = ((x as i32) << SUBPIXEL_BITS) + FIXED_HALF;
            let py = ((y as i32) << SUBPIXEL_BITS) + FIXED_HALF;
            let mut inside = true;
            for (i, (s, t)) in [(1usize, 2usize), (2, 0), (0, 1)].into_iter().enumerate() {
                let ex = p.x[t].wrapping_sub(p.x[s]);
                let ey = p.y[t].wrapping_sub(p.y[s]);
                let v = ex
                    .wrapping_mul(py.wrapping_sub(p.y[s]))
                    .wrapping_sub(ey.wrapping_mul(px.wrapping_sub(p.x[s])));
                inside &= v.wrapping_sub(e.bias[i] as i32) >= 0;
            }
            if inside {
                let z = depth_in_row(p, depth_at_row(p, y), x);
                let idx = ((y - rect.y0) * TILE_W + (x - rect.x0)) as usize;
                if T::passes(z, depth[idx])
                    && on_pass.sample(idx, x, y, z, e.at_pixel(x, y))
                    && depth_write
                {
                    depth[idx] = z;
                }
            }
        }
    }
}

/// How a primitive's own barycentrics map to the original triangle's.
#[derive(Clone, Copy, Debug)]
pub(crate) enum BaryMap {
    Identity,
    Swapped,
    Clipped([Vec3; 3]),
}

/// Per-primitive interpolation state: `1 / w` of its vertices and the map
/// back to the original triangle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Weights {
    inv_w: [f32; 3],
    map: BaryMap,
}

impl Weights {
    /// Placeholder for primitives whose varyings are not interpolated.
    pub const UNUSED: Weights = Weights {
        inv_w: [1.0; 3],
        map: BaryMap::Identity,
    };

    /// `original_w` are the `w` of the original triangle's vertices (used
    /// when the primitive is not clipped).
    #[inline(always)]
    pub fn new(p: &Prim, clips: &[ClipInfo], original_w: [f32; 3]) -> Weights {
        if p.clip != NO_CLIP {
            let info = &clips[p.clip as usize];
            let inv_w = if p.flags & FLAG_TRIANGLE_W != 0 {
                // A whole triangle that setup rotated to start from its
                // smallest depth: the barycentrics are unit vectors, so this
                // is `1 / w` of each of its vertices, the same bits as below.
                let w = Vec3::from_array(original_w);
                info.barycentric.map(|b| 1.0 / b.dot(w))
            } else {
                info.inv_w
            };
            Weights {
                inv_w,
                map: BaryMap::Clipped(info.barycentric),
            }
        } else if p.flags & FLAG_SWAPPED != 0 {
            let w = original_w;
            Weights {
                inv_w: [1.0 / w[0], 1.0 / w[2], 1.0 / w[1]],
                map: BaryMap::Swapped,
            }
        } else {
            Weights {
                inv_w: original_w.map(|w| 1.0 / w),
                map: BaryMap::Identity,
            }
        }
    }

    /// Barycentrics w.r.t. the original triangle from the primitive's edge
    /// values at a covered sample (all `>= 0`, sum = doubled area > 0).
    #[inline(always)]
    pub fn barycentric(&self, e: &[i64; 3], interpolation: Interpolation) -> [f32; 3] {
        let mut l = [e[0] as f32, e[1] as f32, e[2] as f32];
        if interpolation == Interpolation::Perspective {
            for i in 0..3 {
                l[i] *= self.inv_w[i];
            }
        }
        let inv_sum = 1.0 / (l[0] + l[1] + l[2]);
        for v in &mut l {
            *v *= inv_sum;
        }
        match self.map {
            BaryMap::Identity => l,
            BaryMap::Swapped => [l[0], l[2], l[1]],
            BaryMap::Clipped(b) => (b[0] * l[0] + b[1] * l[1] + b[2] * l[2]).to_array(),
        }
    }
}

impl Weights {
    /// [`barycentric`](Self::barycentric) for 8 lanes at once, four per
    /// [`Vec4`] (`l[i][h]`: edge `i` at lanes `4h..4h + 4`, already converted
    /// to `f32`): the same IEEE operations per lane, so the same bits.
    #[inline(always)]
    pub fn barycentric8(
        &self,
        mut l: [[Vec4; 2]; 3],
        interpolation: Interpolation,
    ) -> [[Vec4; 2]; 3] {
        if interpolation == Interpolation::Perspective {
            for (lanes, &inv_w) in l.iter_mut().zip(&self.inv_w) {
                let inv_w = Vec4::splat(inv_w);
                lanes[0] *= inv_w;
                lanes[1] *= inv_w;
            }
        }
        for h in 0..2 {
            let inv_sum = Vec4::ONE / (l[0][h] + l[1][h] + l[2][h]);
            for lanes in &mut l {
                lanes[h] *= inv_sum;
            }
        }
        match self.map {
            BaryMap::Identity => l,
            BaryMap::Swapped => [l[0], l[2], l[1]],
            BaryMap::Clipped(b) => {
                let mut out = [[Vec4::ZERO; 2]; 3];
                for (c, lanes) in out.iter_mut().enumerate() {
                    let (b0, b1, b2) = (
                        Vec4::splat(b[0][c]),
                        Vec4::splat(b[1][c]),
                        Vec4::splat(b[2][c]),
                    );
                    for h in 0..2 {
                        lanes[h] = b0 * l[0][h] + b1 * l[1][h] + b2 * l[2][h];
                    }
                }
                out
            }
        }
    }
}

/// Whether a primitive faces the viewer.
#[inline(always)]
pub(crate) fn front_facing(p: &Prim) -> bool {
    p.flags & FLAG_FRONT != 0
}

/// Window depth of a primitive at the centre of pixel `(x, y)` (the same
/// bits the depth test saw).
#[inline(always)]
pub(crate) fn depth_at(p: &Prim, x: u32, y: u32) -> f32 {
    depth_in_row(p, depth_at_row(p, y), x)
}
