//! Edge functions and the per-tile rasterization loops.

use glam::Vec3;

use crate::setup::{
    ClipInfo, FIXED_HALF, FIXED_ONE, FLAG_FRONT, FLAG_SWAPPED, NO_CLIP, Prim, SUBPIXEL_BITS,
    TILE_H, TILE_W, Viewport, pixel_bounds,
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
        };
        for (i, (s, t)) in [(1usize, 2usize), (2, 0), (0, 1)].into_iter().enumerate() {
            let (sx, sy) = (p.x[s] as i64, p.y[s] as i64);
            let (tx, ty) = (p.x[t] as i64, p.y[t] as i64);
            let a = sy - ty;
            let b = tx - sx;
            e.a[i] = a;
            e.b[i] = b;
            e.c[i] = -(a * sx + b * sy);
            let top_left = a > 0 || (a == 0 && b > 0);
            e.bias[i] = match rule {
                EdgeRule::TopLeft => (!top_left) as i64,
                #[cfg(test)]
                EdgeRule::Inclusive => 0,
                #[cfg(test)]
                EdgeRule::Strict => 1,
                #[cfg(test)]
                EdgeRule::I32FullEvaluation => (!top_left) as i64,
            };
        }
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
}

macro_rules! depth_fns {
    ($($name:ident => $op:tt),*) => {$(
        pub(crate) struct $name;
        impl DepthFn for $name {
            #[inline(always)]
            fn passes(depth: f32, stored: f32) -> bool {
                depth $op stored
            }
        }
    )*};
}
depth_fns!(DepthLess => <, DepthLessEqual => <=, DepthGreater => >, DepthGreaterEqual => >=);

/// `DepthTest::Always`.
pub(crate) struct DepthAlways;
impl DepthFn for DepthAlways {
    #[inline(always)]
    fn passes(_depth: f32, _stored: f32) -> bool {
        true
    }
}

/// Runs `$body` with `$t` bound to the [`DepthFn`] type of a [`DepthTest`].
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

/// The callback of [`raster_prim`]: `(index_in_tile, x, y, depth, edges)`,
/// `edges` the exact (unbiased) edge values at the sample, i.e. the same
/// integers as [`Edges::at_pixel`] (so callers need not re-evaluate them).
pub(crate) trait OnPass: FnMut(usize, u32, u32, f32, [i64; 3]) -> bool {}
impl<F: FnMut(usize, u32, u32, f32, [i64; 3]) -> bool> OnPass for F {}

/// Rasterizes one primitive into one tile: every covered sample whose depth
/// passes `test` against `depth` calls `on_pass(index_in_tile, x, y, depth, edges)`;
/// if that returns `true` and `depth_write` is set, the depth is stored.
///
/// Small primitives walk their bounding box; larger ones walk 8×8 blocks,
/// rejecting blocks outside an edge and skipping the edge tests in blocks
/// fully inside (edge functions are affine, so their extremes over a block
/// are at its corners). Both paths evaluate the same exact integers.
#[inline(always)]
pub(crate) fn raster_prim<T: DepthFn, F: OnPass>(
    p: &Prim,
    e: &Edges,
    rect: &TileRect,
    vp: &Viewport,
    rule: EdgeRule,
    depth: &mut [f32],
    depth_write: bool,
    mut on_pass: F,
) {
    let Some([bx0, by0, bx1, by1]) = pixel_bounds(p, vp) else {
        return;
    };
    let x0 = bx0.max(rect.x0);
    let y0 = by0.max(rect.y0);
    let x1 = bx1.min(rect.x1 - 1);
    let y1 = by1.min(rect.y1 - 1);
    if x0 > x1 || y0 > y1 {
        return;
    }
    #[cfg(test)]
    if rule == EdgeRule::I32FullEvaluation {
        raster_prim_i32::<T, F>(p, rect, [x0, y0, x1, y1], e, depth, depth_write, on_pass);
        return;
    }
    let _ = rule;
    macro_rules! visit {
        () => {
            |x: u32, y: u32, row_depth: f32, row: usize, edges: [i64; 3]| {
                visit_sample::<T, F>(
                    p,
                    rect,
                    depth,
                    depth_write,
                    &mut on_pass,
                    x,
                    y,
                    row_depth,
                    row,
                    edges,
                )
            }
        };
    }
    if (x1 - x0 + 1) * (y1 - y0 + 1) <= BLOCK * BLOCK {
        partial(e, [x0, y0, x1, y1], p, rect, &mut visit!());
        return;
    }
    let mut by = y0;
    while by <= y1 {
        let bye = (by - by % BLOCK + BLOCK - 1).min(y1);
        let mut bx = x0;
        while bx <= x1 {
            let bxe = (bx - bx % BLOCK + BLOCK - 1).min(x1);
            let corners = [
                e.at_pixel(bx, by),
                e.at_pixel(bxe, by),
                e.at_pixel(bx, bye),
                e.at_pixel(bxe, bye),
            ];
            let mut reject = false;
            let mut accept = true;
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
            }
            if !reject && bxe - bx + 1 == BLOCK && bx % BLOCK == 0 {
                // Whole aligned rows of 8 lanes: coverage, depth and test as
                // arrays (exact integers; depth by the formula of
                // `depth_in_row`, so the same bits as the scalar paths).
                let lane_step: [[i64; 8]; 3] = std::array::from_fn(|i| {
                    std::array::from_fn(|k| (e.a[i] << SUBPIXEL_BITS) * k as i64)
                });
                let mut start = e.at_pixel(bx, by);
                for i in 0..3 {
                    start[i] -= e.bias[i];
                }
                for y in by..=bye {
                    let covered: [bool; 8] = if accept {
                        [true; 8]
                    } else {
                        std::array::from_fn(|k| {
                            ((start[0] + lane_step[0][k])
                                | (start[1] + lane_step[1][k])
                                | (start[2] + lane_step[2][k]))
                                >= 0
                        })
                    };
                    let row =
                        ((y - rect.y0) * TILE_W + (bx - rect.x0)) as usize & (TILE_PIXELS - 1) & !7;
                    row8::<T, F>(
                        p,
                        covered,
                        bx,
                        y,
                        row,
                        depth,
                        depth_write,
                        &mut on_pass,
                        [0, 1, 2].map(|i| start[i] + e.bias[i]),
                        e.a.map(|a| a << SUBPIXEL_BITS),
                    );
                    for i in 0..3 {
                        start[i] += e.b[i] << SUBPIXEL_BITS;
                    }
                }
            } else if accept {
                let mut visit = visit!();
                let step = e.a.map(|a| a << SUBPIXEL_BITS);
                let step_y = e.b.map(|b| b << SUBPIXEL_BITS);
                let mut start = e.at_pixel(bx, by);
                for y in by..=bye {
                    let row_depth = depth_at_row(p, y);
                    let row = ((y - rect.y0) * TILE_W) as usize;
                    let mut ev = start;
                    for x in bx..=bxe {
                        visit(x, y, row_depth, row, ev);
                        for i in 0..3 {
                            ev[i] += step[i];
                        }
                    }
                    for i in 0..3 {
                        start[i] += step_y[i];
                    }
                }
            } else if !reject {
                partial(e, [bx, by, bxe, bye], p, rect, &mut visit!());
            }
            bx = bxe + 1;
        }
        by = bye + 1;
    }
}

/// Eight aligned samples of one row (`row` = tile index of the first).
#[inline(always)]
fn row8<T: DepthFn, F: OnPass>(
    p: &Prim,
    covered: [bool; 8],
    x: u32,
    y: u32,
    row: usize,
    depth: &mut [f32],
    depth_write: bool,
    on_pass: &mut F,
    edges0: [i64; 3],
    lane_step: [i64; 3],
) {
    let row_depth = depth_at_row(p, y);
    let px0 = ((x as i32) << SUBPIXEL_BITS) + FIXED_HALF - p.x[0];
    let z: [f32; 8] = std::array::from_fn(|k| {
        (row_depth + p.dzdx * ((px0 + k as i32 * FIXED_ONE) as f32 * (1.0 / 256.0))).clamp(0.0, 1.0)
    });
    let stored: &mut [f32; 8] = (&mut depth[row..row + 8]).try_into().expect("8 lanes");
    let pass: [bool; 8] = std::array::from_fn(|k| covered[k] & T::passes(z[k], stored[k]));
    for k in 0..8 {
        if pass[k]
            && on_pass(
                row + k,
                x + k as u32,
                y,
                z[k],
                [0, 1, 2].map(|i| edges0[i] + lane_step[i] * k as i64),
            )
            && depth_write
        {
            stored[k] = z[k];
        }
    }
}

/// Depth test and fragment hand-off of one covered sample.
#[inline(always)]
fn visit_sample<T: DepthFn, F: OnPass>(
    p: &Prim,
    rect: &TileRect,
    depth: &mut [f32],
    depth_write: bool,
    on_pass: &mut F,
    x: u32,
    y: u32,
    row_depth: f32,
    row: usize,
    edges: [i64; 3],
) {
    let z = depth_in_row(p, row_depth, x);
    let idx = (row + (x - rect.x0) as usize) & (TILE_PIXELS - 1);
    if T::passes(z, depth[idx]) && on_pass(idx, x, y, z, edges) && depth_write {
        depth[idx] = z;
    }
}

/// Samples in `[x0, x1] × [y0, y1]` with per-sample edge tests (exact
/// incremental integer stepping).
#[inline(always)]
fn partial(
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
fn raster_prim_i32<T: DepthFn, F: OnPass>(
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
                    && on_pass(idx, x, y, z, e.at_pixel(x, y))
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
            Weights {
                inv_w: info.inv_w,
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
