//! [`Rasterizer`]: the draw calls, tile scheduling and per-tile passes.

use glam::{BVec4A, IVec4, Vec4};
use std::cell::Cell;
use std::sync::Mutex;

use rayon::prelude::*;

use crate::buffer::Buffer2d;
use crate::raster::{
    BlockBounds, DepthFn, EdgeRule, Edges, Ranked, RowSamples, TILE_PIXELS, TileRect, Visit,
    Weights, front_facing, lane_count, raster_prim, raster_prim_lazy, skips_whole, with_depth_test,
};
use crate::setup::{
    CHUNK, Chunk, ClipInfo, Prim, ProjectedVertex, SetupState, TILE_H, TILE_W, Viewport,
    build_chunk, project_vertices,
};
use crate::types::{
    ClipVertex, DepthTest, DrawStats, Fragment, FragmentRow, FragmentShader, Interpolation,
    PrimitiveResolve, ProvokingVertex, ROW_LANES, RasterConfig, Resolve, RowWeights, Visible,
    VisibleRow, Winner,
};
use crate::varying::Varying;

const NO_WINNER: u32 = u32::MAX;

/// A configured rasterizer. Cheap to create. Between draw calls it keeps
/// its setup and binning allocations for reuse (behind a mutex; concurrent
/// draws on one rasterizer are fine, the loser just allocates afresh).
pub struct Rasterizer {
    config: RasterConfig,
    rule: EdgeRule,
    #[cfg(test)]
    bounds: crate::raster::BoundsVariant,
    #[cfg(test)]
    later_ties_win: bool,
    /// Test builds: [`draw_depth`](Rasterizer::draw_depth)'s batch size in
    /// chunks ([`DEPTH_BATCH_CHUNKS`] unless a test sets another).
    #[cfg(test)]
    depth_batch_chunks: usize,
    /// Test builds: a deliberately broken batched depth pass that clears a
    /// tile again at every batch's visit instead of loading its depth.
    #[cfg(test)]
    depth_batch_forgets: bool,
    cache: Mutex<Cache>,
}

/// Reusable allocations of the setup and binning stages, and of the
/// per-tile row lists ([`TileRows`]).
#[derive(Default)]
struct Cache {
    projected: Vec<ProjectedVertex>,
    chunks: Vec<Chunk>,
    tile_rows: Vec<Vec<RowSlot>>,
}

/// The allocation of a `Vec<&mut [P]>` kept between draw calls with its
/// borrows gone: a type of the same size and alignment as `&mut [P]` (a
/// pointer and a length, whatever `P`), so that the standard library's
/// in-place `collect` hands the allocation over in both directions
/// ([`TileRows`]). Where it does not, a draw call allocates, as before.
type RowSlot = [usize; 2];

/// Row lists kept in the cache at most (a draw call uses one or two).
const ROW_LISTS_KEPT: usize = 4;

impl Clone for Rasterizer {
    fn clone(&self) -> Rasterizer {
        Rasterizer {
            config: self.config,
            rule: self.rule,
            #[cfg(test)]
            bounds: self.bounds,
            #[cfg(test)]
            later_ties_win: self.later_ties_win,
            #[cfg(test)]
            depth_batch_chunks: self.depth_batch_chunks,
            #[cfg(test)]
            depth_batch_forgets: self.depth_batch_forgets,
            cache: Mutex::default(),
        }
    }
}

impl PartialEq for Rasterizer {
    fn eq(&self, other: &Rasterizer) -> bool {
        self.config == other.config && self.rule == other.rule
    }
}

impl std::fmt::Debug for Rasterizer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rasterizer")
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

/// The set-up scene of one draw call; its allocations go back to the cache.
struct Built<'a> {
    cache: &'a Mutex<Cache>,
    projected: Vec<ProjectedVertex>,
    chunks: Vec<Chunk>,
}

impl Drop for Built<'_> {
    fn drop(&mut self) {
        if let Ok(mut cache) = self.cache.lock() {
            cache.projected = std::mem::take(&mut self.projected);
            cache.chunks = std::mem::take(&mut self.chunks);
        }
    }
}

/// The per-tile lists of row segments of one target, in storage that goes
/// back to the rasterizer's cache when dropped (no allocation per draw
/// call once the cache holds one of the right size).
struct TileRows<'c, 'a, P> {
    cache: &'c Mutex<Cache>,
    rows: Vec<&'a mut [P]>,
}

impl<'c, 'a, P> TileRows<'c, 'a, P> {
    /// Empty lists on a cached allocation (a fresh one if none is kept).
    fn new(cache: &'c Mutex<Cache>) -> TileRows<'c, 'a, P> {
        let kept = cache
            .lock()
            .ok()
            .and_then(|mut c| c.tile_rows.pop())
            .unwrap_or_default();
        TileRows {
            cache,
            // Empty: no element is converted, only the allocation moves.
            rows: kept.into_iter().filter_map(|_| None).collect(),
        }
    }

    /// Splits a row-major frame into per-tile lists of row segments: item
    /// `t` of the returned iterator is tile `t`'s rows, top to bottom (the
    /// tiles in row-major order).
    fn split<'s>(
        &'s mut self,
        buf: &'a mut [P],
        vp: &Viewport,
    ) -> impl IndexedParallelIterator<Item = &'s mut [&'a mut [P]]> + use<'s, 'a, P>
    where
        P: Send,
    {
        split_tiles(&mut self.rows, buf, vp)
    }
}

impl<P> Drop for TileRows<'_, '_, P> {
    fn drop(&mut self) {
        let rows = std::mem::take(&mut self.rows);
        let slots: Vec<RowSlot> = rows.into_iter().filter_map(|_| None).collect();
        if let Ok(mut cache) = self.cache.lock()
            && cache.tile_rows.len() < ROW_LISTS_KEPT
        {
            cache.tile_rows.push(slots);
        }
    }
}

/// Splits a row-major frame into per-tile lists of row segments, stored
/// tile after tile in `rows` (cleared first): every tile of a band of
/// [`TILE_H`] pixel rows has the band's row count, so the lists are the
/// chunks of that size, full bands first, then the last band.
pub(crate) fn split_tiles<'s, 'a, P: Send>(
    rows: &'s mut Vec<&'a mut [P]>,
    buf: &'a mut [P],
    vp: &Viewport,
) -> impl IndexedParallelIterator<Item = &'s mut [&'a mut [P]]> + use<'s, 'a, P> {
    let (width, tile_h) = (vp.width as usize, TILE_H as usize);
    let (height, tiles_x) = (vp.height as usize, vp.tiles_x as usize);
    rows.clear();
    rows.resize_with(height * tiles_x, Default::default);
    for (y, row) in buf.chunks_mut(width).enumerate() {
        let band = y / tile_h;
        let band_h = tile_h.min(height - band * tile_h);
        let first = band * tile_h * tiles_x + y % tile_h;
        for (tx, seg) in row.chunks_mut(TILE_W as usize).enumerate() {
            rows[first + tx * band_h] = seg;
        }
    }
    // The full bands' rows come first (at most `height · tiles_x` of them);
    // a last band of zero rows is an empty tail (chunk size kept ≥ 1).
    let full = (height / tile_h) * tile_h * tiles_x;
    let last_h = (height % tile_h).max(1);
    let (head, tail) = rows.split_at_mut(full);
    head.par_chunks_mut(tile_h)
        .chain(tail.par_chunks_mut(last_h))
}

/// The per-vertex pass of a draw call: every vertex projected into
/// `projected` (resized to `vertex_count`), in parallel blocks.
fn project_all(
    projected: &mut Vec<ProjectedVertex>,
    vertex_count: usize,
    position: &(impl Fn(u32) -> Vec4 + Sync),
    s: &SetupState,
) {
    // Every element is overwritten below, so a cached buffer of the
    // right length is reused as it is (no clear pass).
    projected.resize(vertex_count, ProjectedVertex::UNUSED);
    const VERTEX_BLOCK: usize = 4096;
    projected
        .par_chunks_mut(VERTEX_BLOCK)
        .enumerate()
        .for_each(|(b, out)| project_vertices((b * VERTEX_BLOCK) as u32, out, position, s));
}

/// Chunks per batch of [`Rasterizer::draw_depth`]: 64 × 4096 triangles,
/// about 10 MB of records, bin words and tile lists, so the tile pass
/// reads what setup has just written while it is still cached, and the
/// same chunk allocations are reused batch after batch. Measured on
/// `grid_1m_2px depth` (idle machine, wall clock): 1 thread 16 and 64
/// chunks alike, −15 % against one batch; 2 threads 64 chunks level with
/// one batch, 16 chunks +20 %, 4 chunks +60 % (each batch's two parallel
/// phases cost ≈ 0.4 ms of waiting on two threads).
pub(crate) const DEPTH_BATCH_CHUNKS: usize = 64;

/// One primitive of the visibility pass: drawn with `ranked` into `depth`,
/// `winner` set at each sample where it is the nearest so far, and its
/// (chunk, index) pushed onto `refs` if it won one. A macro, not a closure
/// shared by the pass's two walks: the plain walk must see `None` as a
/// constant (a shared closure took 1M flat from 842 to 905 M instructions
/// per frame).
macro_rules! record_winner {
    (($t:ty, $winner:expr, $refs:expr, $rect:expr, $vp:expr, $rule:expr, $write:expr),
     $c:expr, $i:expr, $p:expr, $ranked:expr, $depth:expr $(,)?) => {{
        let mut visit = Visibility {
            winner: &mut *$winner,
            id: $refs.len() as u32,
            used: false,
        };
        raster_prim_lazy::<$t, _>($p, $rect, $vp, $rule, $depth, $write, $ranked, &mut visit);
        if visit.used {
            $refs.push(($c, $i));
        }
    }};
}

/// The visibility pass of one tile, shared by both deferred draws
/// (`draw_deferred_x4`, `draw_deferred_per_primitive`): the tile's depth
/// cleared and its winners reset, then every primitive binned to tile `t`
/// walked, the depth test dispatched once per tile, not per primitive (as
/// in `draw_depth`); `refs` gets the (chunk, index) of each primitive that
/// was the nearest at some sample when drawn, and `winner` holds, per
/// pixel, the index into `refs` of the last one. With depth writes and a
/// strict test (`Less`/`Greater`) the front faces are walked first and the
/// back faces after them, as `draw` does for `ORDER_FREE` shaders: ties in
/// depth go to the earlier submission through the tile-local `ranks`, so
/// every pixel's winner is the one submission order gives, and a back face
/// whose box the front faces already hide is skipped before its set-up
/// (`skips_whole`; 528 and 80k Phong −4.7 / −4.8 % instructions per
/// frame). Otherwise the walk is in submission order. `refs` is in walk
/// order. Evaluates to the tile's rectangle. A macro, not a function: as an
/// `#[inline(always)]` method the per-primitive route compiled to 4.3 %
/// more instructions per 1M-triangle flat frame.
macro_rules! visibility_pass {
    ($rasterizer:expr, $chunks:expr, $t:expr, $vp:expr, $depth:expr, $winner:expr, $refs:expr, $ranks:expr) => {{
        let rasterizer = $rasterizer;
        let cfg = rasterizer.config;
        $depth.fill(cfg.clear_depth);
        $winner.fill(NO_WINNER);
        $refs.clear();
        let rect = tile_rect($vp, $t);
        // As `draw`'s `ORDER_FREE` shaders: which primitive is nearest at a
        // pixel does not depend on the order they are drawn in once ties in
        // depth go to the earlier submission (ranks), so front faces go
        // first and back faces then skip what the front faces hide.
        // Only where the tile's primitives are not tiny (fewer than one per
        // 4 pixels of the tile): tiny back faces cost less to walk than the
        // second walk and the ranks (the 1M sphere: +3 % instructions).
        let reorder = cfg.depth_write
            && matches!(cfg.depth_test, DepthTest::Less | DepthTest::Greater)
            && tile_prim_count($chunks, $t) < TILE_PIXELS / 4;
        with_depth_test!(cfg.depth_test, T => {
            let winner = &mut *$winner;
            let refs = &mut *$refs;
            if reorder {
                let ranks = &mut *$ranks;
                ranks.clear();
                ranks.resize(TILE_PIXELS, 0.0);
                let mut fronts = 0usize;
                let mut bounds = None;
                for front in [true, false] {
                    if !front {
                        if fronts == tile_prim_count($chunks, $t) {
                            break;
                        }
                        let least = cfg.depth_test == DepthTest::Greater;
                        let tile_bounds = BlockBounds::new($depth, least);
                        #[cfg(test)]
                        let tile_bounds = tile_bounds.with_variant(rasterizer.bounds);
                        bounds = Some(tile_bounds);
                    }
                    let ties = !front;
                    #[cfg(test)]
                    let ties = ties || rasterizer.later_ties_win;
                    let mut rank = 0.0f32;
                    for_each_prim($chunks, $t, |c, _, i, p| {
                        rank += 1.0;
                        if front_facing(p) == front {
                            fronts += usize::from(front);
                            let bounds = bounds.as_ref();
                            if let Some(b) = bounds
                                && skips_whole::<T>(p, &rect, b)
                            {
                                return;
                            }
                            record_winner!(
                                (T, winner, refs, &rect, $vp, rasterizer.rule, cfg.depth_write),
                                c,
                                i,
                                p,
                                Some(Ranked {
                                    ranks: &mut ranks[..],
                                    rank,
                                    bounds,
                                    ties,
                                    #[cfg(test)]
                                    later_ties_win: rasterizer.later_ties_win,
                                }),
                                $depth,
                            );
                        }
                    });
                }
            } else {
                for_each_prim($chunks, $t, |c, _, i, p| {
                    record_winner!(
                        (T, winner, refs, &rect, $vp, rasterizer.rule, cfg.depth_write),
                        c,
                        i,
                        p,
                        None,
                        $depth,
                    )
                });
            }
        });
        rect
    }};
}

fn tile_rect(vp: &Viewport, t: usize) -> TileRect {
    let tx = (t % vp.tiles_x as usize) as u32;
    let ty = (t / vp.tiles_x as usize) as u32;
    let x0 = tx * TILE_W;
    let y0 = ty * TILE_H;
    TileRect {
        x0,
        y0,
        x1: (x0 + TILE_W).min(vp.width),
        y1: (y0 + TILE_H).min(vp.height),
    }
}

/// Visits the primitives binned to tile `t` in submission order.
#[inline(always)]
fn for_each_prim(chunks: &[Chunk], t: usize, mut f: impl FnMut(u32, &Chunk, u32, &Prim)) {
    for (c, chunk) in chunks.iter().enumerate() {
        let (start, end) = (chunk.offsets[t] as usize, chunk.offsets[t + 1] as usize);
        for &i in &chunk.items[start..end] {
            f(c as u32, chunk, i, &chunk.prim(i));
        }
    }
}

/// The number of primitives binned to tile `t`.
#[inline]
fn tile_prim_count(chunks: &[Chunk], t: usize) -> usize {
    chunks
        .iter()
        .map(|c| (c.offsets[t + 1] - c.offsets[t]) as usize)
        .sum()
}

/// Whether no primitive is binned to tile `t` (its pixels keep the clear
/// values, so its depth need not even be cleared).
#[inline]
fn tile_is_empty(chunks: &[Chunk], t: usize) -> bool {
    chunks.iter().all(|c| c.offsets[t] == c.offsets[t + 1])
}

fn load_tile<P: Copy>(rows: &[&mut [P]], tile: &mut [P]) {
    for (r, row) in rows.iter().enumerate() {
        let start = r * TILE_W as usize;
        tile[start..start + row.len()].copy_from_slice(row);
    }
}

fn store_tile<P: Copy>(rows: &mut [&mut [P]], tile: &[P]) {
    for (r, row) in rows.iter_mut().enumerate() {
        let start = r * TILE_W as usize;
        let len = row.len();
        row.copy_from_slice(&tile[start..start + len]);
    }
}

/// The fragment stage of one primitive in one tile: per-sample fragments
/// to [`FragmentShader::shade`], aligned 8-lane rows to
/// [`FragmentShader::shade_row`].
struct ShadeVisitor<'a, 'b, V, P, S> {
    prim: &'a Prim,
    edges: &'a Edges,
    interpolation: Interpolation,
    interpolate: bool,
    values: [V; 3],
    /// Computed on the first fragment (most tiny primitives of a dense mesh
    /// produce none in a given tile, and need no divisions).
    weights: Option<Weights>,
    clips: &'a [ClipInfo],
    original_w: [f32; 3],
    flat: V,
    front: bool,
    shader: &'a S,
    colour: &'a mut [&'b mut [P]],
    count: &'a mut u64,
    /// [`FragmentShader::primitive_pixel`], asked at the first fragment.
    pixel: Option<Option<P>>,
}

impl<V, P: Copy, S: FragmentShader<V, P>> ShadeVisitor<'_, '_, V, P, S> {
    #[inline(always)]
    fn weights(&mut self) -> Weights {
        let (p, clips, w) = (self.prim, self.clips, self.original_w);
        *self
            .weights
            .get_or_insert_with(|| Weights::new(p, clips, w))
    }

    /// The primitive's one pixel, if the shader promises one.
    #[inline(always)]
    fn pixel(&mut self) -> Option<P> {
        if !S::PRIMITIVE_PIXEL {
            return None;
        }
        // A match, not `get_or_insert_with`: that was left out of line.
        match self.pixel {
            Some(pixel) => pixel,
            None => {
                let pixel = self.shader.primitive_pixel(self.prim.triangle, self.front);
                self.pixel = Some(pixel);
                pixel
            }
        }
    }
}

impl<V: Varying, P: Copy, S: FragmentShader<V, P>> Visit for &mut ShadeVisitor<'_, '_, V, P, S> {
    #[inline(always)]
    fn sample(&mut self, idx: usize, x: u32, y: u32, z: f32, edges: [i64; 3]) -> bool {
        // Every stepping path must hand over exactly the values a full
        // evaluation gives (checked across the whole test suite, which runs
        // with debug assertions).
        debug_assert_eq!(edges, self.edges.at_pixel(x, y));
        *self.count += 1;
        if let Some(c) = self.pixel() {
            self.colour[idx / TILE_W as usize][idx % TILE_W as usize] = c;
            return true;
        }
        let varying = if self.interpolate {
            V::weighted_sum(
                self.values,
                self.weights().barycentric(&edges, self.interpolation),
            )
        } else {
            self.flat
        };
        let fragment = Fragment {
            x,
            y,
            depth: z,
            varying,
            triangle: self.prim.triangle,
            front_facing: self.front,
        };
        match self.shader.shade(&fragment) {
            Some(c) => {
                self.colour[idx / TILE_W as usize][idx % TILE_W as usize] = c;
                true
            }
            None => false,
        }
    }

    #[inline(always)]
    fn row(&mut self, r: &RowSamples) -> u8 {
        debug_assert_eq!(r.edges(0), self.edges.at_pixel(r.x, r.y));
        *self.count += u64::from(lane_count(r.mask));
        if let Some(c) = self.pixel() {
            let out = &mut self.colour[r.idx / TILE_W as usize][r.idx % TILE_W as usize..];
            if r.mask == 0xff
                && let Some(out) = out.get_mut(..ROW_LANES)
            {
                out.fill(c);
            } else {
                for (k, slot) in out.iter_mut().enumerate().take(ROW_LANES) {
                    if r.mask & (1 << k) != 0 {
                        *slot = c;
                    }
                }
            }
            return r.mask;
        }
        let row = if self.interpolate {
            let lanes = r.edge_lanes_f32(self.edges.small);
            // The i32 lane stepping must convert exactly the i64 values at
            // every fragment lane (checked by the whole suite, debug builds).
            #[cfg(debug_assertions)]
            for k in (0..8).filter(|k| r.mask & (1 << k) != 0) {
                let exact = r.edges(k);
                for i in 0..3 {
                    debug_assert_eq!(lanes[i][k / 4][k % 4], exact[i] as f32);
                }
            }
            FragmentRow::interpolated(
                r.x,
                r.y,
                r.mask,
                r.z,
                self.prim.triangle,
                self.front,
                self.values,
                self.weights().barycentric8(lanes, self.interpolation),
            )
        } else {
            FragmentRow::constant(
                r.x,
                r.y,
                r.mask,
                r.z,
                self.prim.triangle,
                self.front,
                self.flat,
            )
        };
        let out = &mut self.colour[r.idx / TILE_W as usize][r.idx % TILE_W as usize..];
        self.shader.shade_row(&row, out)
    }
}

/// The visitor of depth-only passes: every fragment is kept.
struct KeepAll;

impl Visit for KeepAll {
    #[inline(always)]
    fn sample(&mut self, _idx: usize, _x: u32, _y: u32, _z: f32, _edges: [i64; 3]) -> bool {
        true
    }

    #[inline(always)]
    fn row(&mut self, r: &RowSamples) -> u8 {
        r.mask
    }
}

/// The visitor of the deferred visibility pass: every fragment that passes
/// the depth test makes primitive `id` the winner of its pixel.
struct Visibility<'a> {
    winner: &'a mut [u32],
    id: u32,
    used: bool,
}

impl Visit for &mut Visibility<'_> {
    #[inline(always)]
    fn sample(&mut self, idx: usize, _x: u32, _y: u32, _z: f32, _edges: [i64; 3]) -> bool {
        self.winner[idx] = self.id;
        self.used = true;
        true
    }

    #[inline(always)]
    fn row(&mut self, r: &RowSamples) -> u8 {
        let lanes = &mut self.winner[r.idx..r.idx + 8];
        if r.mask == 0xff {
            lanes.fill(self.id);
        } else {
            for (k, lane) in lanes.iter_mut().enumerate() {
                if r.mask & (1 << k) != 0 {
                    *lane = self.id;
                }
            }
        }
        self.used |= r.mask != 0;
        r.mask
    }
}

impl Rasterizer {
    /// A rasterizer with the given fixed-function state.
    pub fn new(config: RasterConfig) -> Rasterizer {
        Rasterizer {
            config,
            rule: EdgeRule::TopLeft,
            #[cfg(test)]
            bounds: crate::raster::BoundsVariant::Sound,
            #[cfg(test)]
            later_ties_win: false,
            #[cfg(test)]
            depth_batch_chunks: DEPTH_BATCH_CHUNKS,
            #[cfg(test)]
            depth_batch_forgets: false,
            cache: Mutex::default(),
        }
    }

    /// The fixed-function state.
    pub fn config(&self) -> &RasterConfig {
        &self.config
    }

    /// Test builds: the address and capacity of every row list the cache
    /// holds.
    #[cfg(test)]
    pub(crate) fn cached_row_lists(&self) -> Vec<(usize, usize)> {
        let cache = self.cache.lock().expect("cache");
        cache
            .tile_rows
            .iter()
            .map(|v| (v.as_ptr() as usize, v.capacity()))
            .collect()
    }

    /// Test builds: the same rasterizer with a deliberately broken edge rule.
    #[cfg(test)]
    pub(crate) fn with_rule(mut self, rule: EdgeRule) -> Rasterizer {
        self.rule = rule;
        self
    }

    /// Test builds: the same rasterizer with ties in depth won by the later
    /// submission in reordered draws (the broken variant of [`Ranked`]).
    #[cfg(test)]
    pub(crate) fn with_later_ties_win(mut self) -> Rasterizer {
        self.later_ties_win = true;
        self
    }

    /// Test builds: the same rasterizer with [`draw_depth`](Self::draw_depth)
    /// in batches of `chunks` chunks (`usize::MAX`: one batch, every tile
    /// visited once), `forgets`: the broken variant that clears a tile at
    /// every visit.
    #[cfg(test)]
    pub(crate) fn with_depth_batches(mut self, chunks: usize, forgets: bool) -> Rasterizer {
        self.depth_batch_chunks = chunks;
        self.depth_batch_forgets = forgets;
        self
    }

    /// Test builds: the same rasterizer skipping blocks of back faces as
    /// `variant` says (see [`BlockBounds`]).
    #[cfg(test)]
    pub(crate) fn with_bounds(mut self, variant: crate::raster::BoundsVariant) -> Rasterizer {
        self.bounds = variant;
        self
    }

    fn setup_state(&self, viewport: Viewport) -> SetupState {
        SetupState {
            viewport,
            cull: self.config.cull,
            front_face: self.config.front_face,
            clip_depth: self.config.clip_depth,
        }
    }

    /// Parallel per-vertex projection, then parallel setup and binning in
    /// chunks of `CHUNK` triangles; the chunk list is in submission order
    /// whatever the thread count.
    fn build(
        &self,
        viewport: Viewport,
        vertex_count: usize,
        triangles: &[[u32; 3]],
        position: impl Fn(u32) -> Vec4 + Sync,
        stats: &mut DrawStats,
    ) -> Built<'_> {
        let s = self.setup_state(viewport);
        let (mut projected, mut chunks) = match self.cache.lock() {
            Ok(mut cache) => (
                std::mem::take(&mut cache.projected),
                std::mem::take(&mut cache.chunks),
            ),
            Err(_) => (Vec::new(), Vec::new()),
        };
        project_all(&mut projected, vertex_count, &position, &s);
        chunks.resize_with(triangles.len().div_ceil(CHUNK), Chunk::default);
        chunks
            .par_iter_mut()
            .zip(triangles.par_chunks(CHUNK))
            .enumerate()
            .for_each(|(i, (chunk, tris))| {
                build_chunk(chunk, &s, i * CHUNK, tris, &projected, &position)
            });
        for c in &chunks {
            stats.triangles_culled += c.culled;
            stats.triangles_clipped += c.clipped;
        }
        Built {
            cache: &self.cache,
            projected,
            chunks,
        }
    }

    /// The prologue of every draw call: the viewport of a `width` × `height`
    /// target (`None` = an unusable target: nothing is drawn and every
    /// triangle counts as culled, returned as `Err`), then [`build`](Self::build).
    fn prepare(
        &self,
        size: Option<(u32, u32)>,
        vertex_count: usize,
        triangles: &[[u32; 3]],
        position: impl Fn(u32) -> Vec4 + Sync,
    ) -> Result<(Viewport, Built<'_>, DrawStats), DrawStats> {
        let mut stats = DrawStats {
            triangles_submitted: triangles.len() as u64,
            ..DrawStats::default()
        };
        let Some(vp) = size.and_then(|(w, h)| Viewport::new(w, h)) else {
            stats.triangles_culled = stats.triangles_submitted;
            return Err(stats);
        };
        let built = self.build(vp, vertex_count, triangles, position, &mut stats);
        Ok((vp, built, stats))
    }

    /// Draws one whole frame in one call: every tile's colour is cleared to
    /// `clear` and its depth to [`RasterConfig::clear_depth`] (tile-local
    /// depth, never a full-frame depth pass), then the triangles are drawn in
    /// submission order. Uses the current rayon thread pool; the output is
    /// bit-identical for any thread count.
    ///
    /// Triangles with an out-of-range vertex index are skipped (counted as
    /// culled). Targets larger than [`MAX_TARGET_SIZE`](crate::MAX_TARGET_SIZE)
    /// on a side, or empty, are left untouched.
    pub fn draw<V: Varying, P: Copy + Send + Sync, S: FragmentShader<V, P>>(
        &self,
        vertices: &[ClipVertex<V>],
        triangles: &[[u32; 3]],
        shader: &S,
        clear: P,
        target: &mut Buffer2d<P>,
    ) -> DrawStats {
        let (vp, built, mut stats) = match self.prepare(
            Some((target.width(), target.height())),
            vertices.len(),
            triangles,
            |i| vertices[i as usize].position,
        ) {
            Ok(prepared) => prepared,
            Err(stats) => return stats,
        };
        let clear_depth = self.config.clear_depth;
        let mut tiles = TileRows::new(&self.cache);
        stats.fragments_shaded = tiles
            .split(target.as_mut_slice(), &vp)
            .enumerate()
            .map_init(
                || (vec![clear_depth; TILE_PIXELS], Vec::new()),
                |(depth, ranks), (t, rows)| {
                    // Colour is written straight into the target's rows (no
                    // tile-local copy to store back); depth stays tile-local.
                    for row in rows.iter_mut() {
                        row.fill(clear);
                    }
                    if tile_is_empty(&built.chunks, t) {
                        return 0;
                    }
                    depth.fill(clear_depth);
                    self.shade_tile(
                        &built.chunks,
                        t,
                        &vp,
                        vertices,
                        triangles,
                        shader,
                        rows,
                        depth,
                        Some(ranks),
                    )
                },
            )
            .sum();
        stats
    }

    /// Like [`draw`](Self::draw), but depth lives in a caller-owned
    /// full-frame buffer and nothing is cleared (multi-pass rendering).
    /// `depth` must have the target's size; otherwise nothing is drawn and
    /// every triangle counts as culled.
    pub fn draw_with_depth<V: Varying, P: Copy + Send + Sync, S: FragmentShader<V, P>>(
        &self,
        vertices: &[ClipVertex<V>],
        triangles: &[[u32; 3]],
        shader: &S,
        target: &mut Buffer2d<P>,
        depth: &mut Buffer2d<f32>,
    ) -> DrawStats {
        let same_size = depth.width() == target.width() && depth.height() == target.height();
        let (vp, built, mut stats) = match self.prepare(
            same_size.then_some((target.width(), target.height())),
            vertices.len(),
            triangles,
            |i| vertices[i as usize].position,
        ) {
            Ok(prepared) => prepared,
            Err(stats) => return stats,
        };
        if target.as_slice().is_empty() {
            return stats;
        }
        let (mut colour_tiles, mut depth_tiles) =
            (TileRows::new(&self.cache), TileRows::new(&self.cache));
        stats.fragments_shaded = colour_tiles
            .split(target.as_mut_slice(), &vp)
            .zip(depth_tiles.split(depth.as_mut_slice(), &vp))
            .enumerate()
            .map_init(
                || vec![0.0f32; TILE_PIXELS],
                |depth, (t, (colour_rows, depth_rows))| {
                    load_tile(depth_rows, depth);
                    let n = self.shade_tile(
                        &built.chunks,
                        t,
                        &vp,
                        vertices,
                        triangles,
                        shader,
                        colour_rows,
                        depth,
                        None,
                    );
                    store_tile(depth_rows, depth);
                    n
                },
            )
            .sum();
        stats
    }

    /// Depth only (a z pre-pass or shadow map): every pixel's depth is
    /// cleared to [`RasterConfig::clear_depth`], then the triangles are
    /// drawn. `fragments_shaded` stays 0 (there is no fragment stage).
    ///
    /// Set up and drawn in batches of 64 chunks (256k triangles): each
    /// batch's chunks are set up in parallel, then every tile they touch is
    /// drawn in parallel, its depth carried from batch to batch in `depth`
    /// itself (cleared at a tile's first visit, loaded at later ones), so
    /// each tile still sees its primitives in submission order.
    pub fn draw_depth(
        &self,
        positions: &[Vec4],
        triangles: &[[u32; 3]],
        depth: &mut Buffer2d<f32>,
    ) -> DrawStats {
        let mut stats = DrawStats {
            triangles_submitted: triangles.len() as u64,
            ..DrawStats::default()
        };
        let Some(vp) = Viewport::new(depth.width(), depth.height()) else {
            stats.triangles_culled = stats.triangles_submitted;
            return stats;
        };
        let s = self.setup_state(vp);
        let position = |i: u32| positions[i as usize];
        let (mut projected, mut chunks) = match self.cache.lock() {
            Ok(mut cache) => (
                std::mem::take(&mut cache.projected),
                std::mem::take(&mut cache.chunks),
            ),
            Err(_) => (Vec::new(), Vec::new()),
        };
        project_all(&mut projected, positions.len(), &position, &s);
        #[cfg(test)]
        let batch = self.depth_batch_chunks;
        #[cfg(not(test))]
        let batch = DEPTH_BATCH_CHUNKS;
        let batch_triangles = batch.saturating_mul(CHUNK);
        // Only one batch of chunks is live; the cache keeps any more that an
        // earlier draw call allocated (not truncated, for the next one).
        let live_chunks = triangles.len().div_ceil(CHUNK).min(batch);
        if chunks.len() < live_chunks {
            chunks.resize_with(live_chunks, Chunk::default);
        }
        let clear_depth = self.config.clear_depth;
        let cfg = self.config;
        let mut tile_rows = TileRows::new(&self.cache);
        // Kept across the batches (one small vector of the tiles' lists).
        let mut tiles: Vec<_> = tile_rows.split(depth.as_mut_slice(), &vp).collect();
        // Whether a tile's depth in `depth` is its own yet (drawn by an
        // earlier batch) or still to be cleared.
        let mut drawn = vec![false; tiles.len()];
        for (b, tris) in triangles.chunks(batch_triangles).enumerate() {
            let live = &mut chunks[..tris.len().div_ceil(CHUNK)];
            let first = b * batch_triangles;
            live.par_iter_mut()
                .zip(tris.par_chunks(CHUNK))
                .enumerate()
                .for_each(|(i, (chunk, tris))| {
                    build_chunk(chunk, &s, first + i * CHUNK, tris, &projected, &position)
                });
            for c in live.iter() {
                stats.triangles_culled += c.culled;
                stats.triangles_clipped += c.clipped;
            }
            let live = &*live;
            tiles
                .par_iter_mut()
                .zip(drawn.par_iter_mut())
                .enumerate()
                .for_each_init(
                    || vec![clear_depth; TILE_PIXELS],
                    |tile, (t, (rows, drawn))| {
                        if tile_is_empty(live, t) {
                            return;
                        }
                        #[cfg(test)]
                        let reload = *drawn && !self.depth_batch_forgets;
                        #[cfg(not(test))]
                        let reload = *drawn;
                        if reload {
                            load_tile(rows, tile);
                        } else {
                            tile.fill(clear_depth);
                        }
                        *drawn = true;
                        let rect = tile_rect(&vp, t);
                        // The depth test is dispatched once per tile, not per primitive.
                        with_depth_test!(cfg.depth_test, T => for_each_prim(live, t, |_, _, _, p| {
                            raster_prim_lazy::<T, _>(p, &rect, &vp, self.rule, tile, cfg.depth_write, None, KeepAll);
                        }));
                        store_tile(rows, tile);
                    },
                );
        }
        // Tiles no primitive touched keep the clear value.
        tiles
            .par_iter_mut()
            .zip(drawn)
            .filter(|(_, drawn)| !drawn)
            .for_each(|(rows, _)| {
                for row in rows.iter_mut() {
                    row.fill(clear_depth);
                }
            });
        drop(Built {
            cache: &self.cache,
            projected,
            chunks,
        });
        stats
    }

    /// Draws the primitives of one tile with the fragment shader; returns the
    /// number of shader calls.
    ///
    /// With `ranks` (a reusable buffer), a shader that is
    /// [`FragmentShader::ORDER_FREE`], a strict depth test (`Less`,
    /// `Greater`) and depth writes, the tile's front-facing primitives are
    /// drawn first and its back-facing ones after them, ties in depth going
    /// to the earlier submission ([`Ranked`]): the same pixels as drawing
    /// in submission order, but the back faces of closed meshes, which are
    /// then mostly hidden, are no longer shaded before the front faces
    /// overdraw them.
    ///
    /// The depth test is dispatched here, once per tile, so that each
    /// test's walk inlines into its own copy of the tile loop (a match per
    /// primitive kept the per-primitive closure out of line).
    fn shade_tile<V: Varying, P: Copy, S: FragmentShader<V, P>>(
        &self,
        chunks: &[Chunk],
        t: usize,
        vp: &Viewport,
        vertices: &[ClipVertex<V>],
        triangles: &[[u32; 3]],
        shader: &S,
        colour: &mut [&mut [P]],
        depth: &mut [f32],
        ranks: Option<&mut Vec<f32>>,
    ) -> u64 {
        with_depth_test!(self.config.depth_test, T => self.shade_tile_with::<T, V, P, S>(
            chunks, t, vp, vertices, triangles, shader, colour, depth, ranks,
        ))
    }

    /// [`shade_tile`](Self::shade_tile) for one depth test `T`.
    fn shade_tile_with<T: DepthFn, V: Varying, P: Copy, S: FragmentShader<V, P>>(
        &self,
        chunks: &[Chunk],
        t: usize,
        vp: &Viewport,
        vertices: &[ClipVertex<V>],
        triangles: &[[u32; 3]],
        shader: &S,
        colour: &mut [&mut [P]],
        depth: &mut [f32],
        ranks: Option<&mut Vec<f32>>,
    ) -> u64 {
        let cfg = &self.config;
        let rect = tile_rect(vp, t);
        let mut count = 0u64;
        let interpolate = size_of::<V>() != 0 && cfg.interpolation != Interpolation::Flat;
        // A macro, not a closure: the body must inline into both loops.
        macro_rules! draw_prim {
            ($chunk:expr, $p:expr, $ranked:expr, $depth:expr) => {{
                let (chunk, p): (&Chunk, &Prim) = ($chunk, $p);
                let ranked: Option<Ranked<'_>> = $ranked;
                let depth: &mut [f32] = $depth;
                // Setup only emits triangles whose indices are in range. Nothing
                // is fetched for a zero-sized varying (flat shading's `()`), and
                // the interpolation weights only at the first fragment that uses them.
                let (values, original_w) = if size_of::<V>() == 0 {
                    ([vertices[0].varying; 3], [1.0; 3])
                } else {
                    // Explicit indexing: `array::map` closures do not always inline.
                    let [a, b, c] = triangles[p.triangle as usize];
                    let (a, b, c) = (
                        &vertices[a as usize],
                        &vertices[b as usize],
                        &vertices[c as usize],
                    );
                    (
                        [a.varying, b.varying, c.varying],
                        [a.position.w, b.position.w, c.position.w],
                    )
                };
                let flat = match cfg.provoking_vertex {
                    ProvokingVertex::First => values[0],
                    ProvokingVertex::Last => values[2],
                };
                let e = Edges::new(p, self.rule);
                let mut visit = ShadeVisitor {
                    prim: p,
                    edges: &e,
                    interpolation: cfg.interpolation,
                    interpolate,
                    values,
                    weights: (!interpolate).then_some(Weights::UNUSED),
                    clips: &chunk.clips,
                    original_w,
                    flat,
                    front: front_facing(p),
                    shader,
                    colour: &mut *colour,
                    count: &mut count,
                    pixel: None,
                };
                raster_prim::<T, _>(
                    p,
                    &e,
                    &rect,
                    vp,
                    self.rule,
                    depth,
                    cfg.depth_write,
                    ranked,
                    &mut visit,
                );
            }};
        }
        let reorder = S::ORDER_FREE
            && cfg.depth_write
            && matches!(cfg.depth_test, DepthTest::Less | DepthTest::Greater)
            && tile_prim_count(chunks, t) < 1 << 24;
        if !S::ORDER_FREE {
            // Known at compile time: the plain loop, nothing else compiled.
            for_each_prim(chunks, t, |_, chunk, _, p| {
                draw_prim!(chunk, p, None, &mut *depth)
            });
            return count;
        }
        // One closure for both orders (one copy of the walk: measured
        // faster than a copy per loop).
        let mut draw = |chunk: &Chunk, p: &Prim, ranked: Option<Ranked<'_>>, depth: &mut [f32]| {
            draw_prim!(chunk, p, ranked, depth)
        };
        match ranks {
            Some(ranks) if reorder => {
                ranks.clear();
                ranks.resize(TILE_PIXELS, 0.0);
                let mut fronts = 0usize;
                let mut bounds = None;
                for front in [true, false] {
                    if !front {
                        if fronts == tile_prim_count(chunks, t) {
                            break;
                        }
                        // From here on stored depths only get better: the
                        // back faces skip the blocks they lie beyond.
                        let least = cfg.depth_test == DepthTest::Greater;
                        let tile_bounds = BlockBounds::new(depth, least);
                        #[cfg(test)]
                        let tile_bounds = tile_bounds.with_variant(self.bounds);
                        bounds = Some(tile_bounds);
                    }
                    // The front faces come first and in order: no tie of
                    // theirs can pass (see [`Ranked::ties`]). Test builds:
                    // the broken later-ties-win variant compares everywhere.
                    let ties = !front;
                    #[cfg(test)]
                    let ties = ties || self.later_ties_win;
                    let mut rank = 0.0f32;
                    for_each_prim(chunks, t, |_, chunk, _, p| {
                        rank += 1.0;
                        if front_facing(p) == front {
                            fronts += usize::from(front);
                            let bounds = bounds.as_ref();
                            if let Some(b) = bounds
                                && skips_whole::<T>(p, &rect, b)
                            {
                                return;
                            }
                            let ranks = &mut ranks[..];
                            draw(
                                chunk,
                                p,
                                Some(Ranked {
                                    ranks,
                                    rank,
                                    bounds,
                                    ties,
                                    #[cfg(test)]
                                    later_ties_win: self.later_ties_win,
                                }),
                                depth,
                            );
                        }
                    });
                }
            }
            _ => for_each_prim(chunks, t, |_, chunk, _, p| draw(chunk, p, None, depth)),
        }
        count
    }

    /// Deferred shading: per tile, a depth-only visibility pass records the
    /// nearest triangle of every pixel, then `resolve(x, y, visible)` is called
    /// exactly once per covered pixel (in row-major order within the tile);
    /// uncovered pixels get `background`. [`Visible::barycentric`] is always
    /// perspective-correct, whatever [`RasterConfig::interpolation`] says.
    pub fn draw_deferred<P: Copy + Send + Sync, R: Fn(u32, u32, &Visible) -> P + Sync>(
        &self,
        positions: &[Vec4],
        triangles: &[[u32; 3]],
        resolve: &R,
        background: P,
        target: &mut Buffer2d<P>,
    ) -> DrawStats {
        self.draw_deferred_x4(positions, triangles, resolve, background, target)
    }

    /// [`draw_deferred`](Self::draw_deferred) with a [`Resolve`] stage that
    /// may resolve four pixels at once ([`Resolve::resolve_x4`]): each tile
    /// row is handed over in aligned groups of four pixels (groups with no
    /// covered pixel are skipped), so a resolve that shades four lanes per
    /// call (e.g. `lucerna_reflection::shade_x4`) can. Every covered pixel is
    /// still resolved exactly once, with the same [`Visible`].
    pub fn draw_deferred_x4<P: Copy + Send + Sync, R: Resolve<P>>(
        &self,
        positions: &[Vec4],
        triangles: &[[u32; 3]],
        resolve: &R,
        background: P,
        target: &mut Buffer2d<P>,
    ) -> DrawStats {
        let (vp, built, mut stats) = match self.prepare(
            Some((target.width(), target.height())),
            positions.len(),
            triangles,
            |i| positions[i as usize],
        ) {
            Ok(prepared) => prepared,
            Err(stats) => return stats,
        };
        let cfg = self.config;
        let mut tiles = TileRows::new(&self.cache);
        stats.fragments_shaded = tiles
            .split(target.as_mut_slice(), &vp)
            .enumerate()
            .map_init(
                || {
                    (
                        vec![0.0f32; TILE_PIXELS],
                        vec![NO_WINNER; TILE_PIXELS],
                        Vec::<(u32, u32)>::new(),
                        Vec::<f32>::new(),
                    )
                },
                |(depth, winner, refs, ranks), (t, rows)| {
                    if tile_is_empty(&built.chunks, t) {
                        for row in rows.iter_mut() {
                            row.fill(background);
                        }
                        return 0;
                    }
                    let rect =
                        visibility_pass!(self, &built.chunks, t, &vp, depth, winner, refs, ranks);
                    resolve_tile(
                        &built.chunks,
                        refs,
                        winner,
                        // With depth writes on, the depth buffer holds the
                        // winner's depth (the same bits as `depth_at`).
                        cfg.depth_write.then_some(&depth[..]),
                        &rect,
                        positions,
                        triangles,
                        resolve,
                        background,
                        rows,
                    )
                },
            )
            .sum();
        stats
    }

    /// Deferred drawing for a stage with one value per primitive (flat
    /// shading, ids): per tile, the visibility pass of
    /// [`draw_deferred_x4`](Self::draw_deferred_x4), then one
    /// [`PrimitiveResolve::resolve_primitives`] call with the tile's
    /// distinct winning primitives (each primitive that is the nearest at
    /// some pixel of the tile, once, in the row-major order of its first
    /// such pixel), whose values are written to the pixels each is nearest
    /// at; uncovered pixels get `background`. The same pixels as
    /// `draw_deferred_x4` with a resolve that returns the value of
    /// `(visible.triangle, visible.front_facing)`, without any barycentric,
    /// depth or per-pixel call; the same for any thread count.
    /// [`DrawStats::fragments_shaded`] counts the covered pixels.
    pub fn draw_deferred_per_primitive<P: Copy + Send + Sync, R: PrimitiveResolve<P>>(
        &self,
        positions: &[Vec4],
        triangles: &[[u32; 3]],
        resolve: &R,
        background: P,
        target: &mut Buffer2d<P>,
    ) -> DrawStats {
        let (vp, built, mut stats) = match self.prepare(
            Some((target.width(), target.height())),
            positions.len(),
            triangles,
            |i| positions[i as usize],
        ) {
            Ok(prepared) => prepared,
            Err(stats) => return stats,
        };
        let mut tiles = TileRows::new(&self.cache);
        stats.fragments_shaded = tiles
            .split(target.as_mut_slice(), &vp)
            .enumerate()
            .map_init(
                || {
                    (
                        vec![0.0f32; TILE_PIXELS],
                        vec![NO_WINNER; TILE_PIXELS],
                        Vec::<(u32, u32)>::new(),
                        Vec::<f32>::new(),
                        PerPrimitive::default(),
                    )
                },
                |(depth, winner, refs, ranks, scratch), (t, rows)| {
                    if tile_is_empty(&built.chunks, t) {
                        for row in rows.iter_mut() {
                            row.fill(background);
                        }
                        return 0;
                    }
                    visibility_pass!(self, &built.chunks, t, &vp, depth, winner, refs, ranks);
                    scratch.resolve_tile(&built.chunks, refs, winner, resolve, background, rows)
                },
            )
            .sum();
        stats
    }

    /// A full-frame visibility buffer: the nearest triangle of every pixel
    /// (for tests, tools and ray-cast comparisons).
    pub fn visibility(
        &self,
        positions: &[Vec4],
        triangles: &[[u32; 3]],
        width: u32,
        height: u32,
    ) -> Buffer2d<Option<Visible>> {
        let mut out = Buffer2d::new(width, height, None);
        self.draw_deferred(
            positions,
            triangles,
            &|_, _, v: &Visible| Some(*v),
            None,
            &mut out,
        );
        out
    }
}

/// The resolve half of a deferred tile; returns the number of resolved pixels.
///
/// Each tile row goes to [`Resolve::resolve_row`] in aligned runs of 8
/// pixels (runs with no covered pixel only get the background). The
/// primitives that won a pixel of the tile are set up once per tile
/// ([`RunPrim`]: edges, barycentric weights, lane offsets), and a run gets
/// the barycentrics of every primitive it covers eight lanes at a time
/// ([`Weights::barycentric8`], the same IEEE operations as
/// [`Weights::barycentric`] per lane), each lane keeping its own winner's:
/// a run on one primitive in one evaluation, a mixed run in one per
/// primitive it covers. Either way lane `k` carries the [`Visible`] the
/// per-pixel reference gives (tested: `tests::resolve_rows`).
fn resolve_tile<P: Copy, R: Resolve<P>>(
    chunks: &[Chunk],
    refs: &[(u32, u32)],
    winner: &[u32],
    depth: Option<&[f32]>,
    rect: &TileRect,
    positions: &[Vec4],
    triangles: &[[u32; 3]],
    resolve: &R,
    background: P,
    rows: &mut [&mut [P]],
) -> u64 {
    // The table's storage is kept per thread between tiles (taken, so a
    // nested resolve on the same thread would just start an empty one).
    let mut entries = RUN_PRIMS.take();
    entries.clear();
    entries.resize_with(refs.len(), || None);
    let mut table = RunTable {
        entries,
        chunks,
        refs,
        positions,
        triangles,
    };
    let depth = if resolve.reads_depth() { depth } else { None };
    let exact = refs.len() <= MAX_EXACT_ID as usize;
    let mut count = 0u64;
    for (r, row) in rows.iter_mut().enumerate() {
        let y = rect.y0 + r as u32;
        let start = r * TILE_W as usize;
        let winners = &winner[start..start + row.len()];
        for (g, out) in row.chunks_mut(ROW_LANES).enumerate() {
            let ws = &winners[g * ROW_LANES..];
            let ids = match ws.first_chunk::<ROW_LANES>() {
                Some(ids) => *ids,
                None => {
                    // The last run of a target whose width is not a
                    // multiple of 8.
                    let mut ids = [NO_WINNER; ROW_LANES];
                    ids[..ws.len()].copy_from_slice(ws);
                    ids
                }
            };
            let ids = RunIds::new(ids, exact);
            let mask = ids.covered();
            if mask != 0xff {
                if mask == 0 {
                    out.fill(background);
                    continue;
                }
                for (k, slot) in out.iter_mut().enumerate() {
                    if mask & (1 << k) == 0 {
                        *slot = background;
                    }
                }
            }
            count += u64::from(mask.count_ones());
            let x0 = rect.x0 + (g * ROW_LANES) as u32;
            let idx = start + g * ROW_LANES;
            let run = Run {
                ids: &ids,
                mask,
                x0,
                y,
                depths: depth.map(|d| &d[idx..idx + out.len()]),
                reads_depth: resolve.reads_depth(),
                reads_barycentrics: resolve.reads_barycentrics(),
            };
            resolve.resolve_row(x0, y, &run.visible_row(&mut table), out);
        }
    }
    RUN_PRIMS.set(table.entries);
    count
}

/// The per-thread tables of [`Rasterizer::draw_deferred_per_primitive`]'s
/// tile resolve, reused from tile to tile.
struct PerPrimitive<P> {
    /// By winner id + 1 (so `NO_WINNER` wraps to 0): the index of its value
    /// in `values`; 0 (the background) for ids that won no pixel.
    slot: Vec<u32>,
    /// The tile's distinct winners.
    winners: Vec<Winner>,
    /// The background, then the value of each of `winners`.
    values: Vec<P>,
}

impl<P> Default for PerPrimitive<P> {
    fn default() -> Self {
        PerPrimitive {
            slot: Vec::new(),
            winners: Vec::new(),
            values: Vec::new(),
        }
    }
}

impl<P: Copy> PerPrimitive<P> {
    /// The resolve half of a per-primitive deferred tile: collects the
    /// distinct winners of the tile's pixels, resolves them in one call and
    /// writes each pixel its winner's value (or `background`); returns the
    /// number of covered pixels.
    fn resolve_tile<R: PrimitiveResolve<P>>(
        &mut self,
        chunks: &[Chunk],
        refs: &[(u32, u32)],
        winner: &[u32],
        resolve: &R,
        background: P,
        rows: &mut [&mut [P]],
    ) -> u64 {
        self.slot.clear();
        self.slot.resize(refs.len() + 1, 0);
        self.winners.clear();
        for (r, row) in rows.iter().enumerate() {
            let start = r * TILE_W as usize;
            let mut last = NO_WINNER;
            for &id in &winner[start..start + row.len()] {
                // Runs of one winner are common: its slot is set already.
                if id == last {
                    continue;
                }
                last = id;
                let slot = &mut self.slot[id.wrapping_add(1) as usize];
                if *slot == 0 && id != NO_WINNER {
                    let (ci, pi) = refs[id as usize];
                    let prim = chunks[ci as usize].prim(pi);
                    self.winners.push(Winner {
                        triangle: prim.triangle,
                        front_facing: front_facing(&prim),
                    });
                    *slot = self.winners.len() as u32;
                }
            }
        }
        self.values.clear();
        self.values.resize(self.winners.len() + 1, background);
        resolve.resolve_primitives(&self.winners, &mut self.values[1..]);
        let mut covered = 0u64;
        for (r, row) in rows.iter_mut().enumerate() {
            let start = r * TILE_W as usize;
            for (out, &id) in row.iter_mut().zip(&winner[start..]) {
                *out = self.values[self.slot[id.wrapping_add(1) as usize] as usize];
                covered += u64::from(id != NO_WINNER);
            }
        }
        covered
    }
}

thread_local! {
    /// [`resolve_tile`]'s primitive table, reused from tile to tile.
    static RUN_PRIMS: Cell<Vec<Option<RunPrim>>> = const { Cell::new(Vec::new()) };
}

/// The [`RunPrim`] of every primitive that won a pixel of the tile while
/// it was drawn (by winner id), each set up the first time a run needs it:
/// primitives whose pixels later primitives took all of (back faces drawn
/// before the front, most of them with a million triangles) never are.
struct RunTable<'a> {
    entries: Vec<Option<RunPrim>>,
    chunks: &'a [Chunk],
    refs: &'a [(u32, u32)],
    positions: &'a [Vec4],
    triangles: &'a [[u32; 3]],
}

impl RunTable<'_> {
    #[inline(always)]
    fn get(&mut self, id: u32) -> &RunPrim {
        let slot = &mut self.entries[id as usize];
        if slot.is_none() {
            let (ci, pi) = self.refs[id as usize];
            let chunk = &self.chunks[ci as usize];
            build_run_prim(slot, chunk, pi, self.positions, self.triangles);
        }
        match slot {
            Some(p) => p,
            None => unreachable!("set above"),
        }
    }

    /// The primitive `id` itself (for its depth).
    #[inline(always)]
    fn prim(&self, id: u32) -> Prim {
        let (ci, pi) = self.refs[id as usize];
        self.chunks[ci as usize].prim(pi)
    }
}

/// Sets `slot` to primitive `pi`'s [`RunPrim`]: out of line (once per
/// primitive, not per run), writing the record in place.
#[inline(never)]
fn build_run_prim(
    slot: &mut Option<RunPrim>,
    chunk: &Chunk,
    pi: u32,
    positions: &[Vec4],
    triangles: &[[u32; 3]],
) {
    *slot = Some(RunPrim::new(
        chunk.prim(pi),
        &chunk.clips,
        positions,
        triangles,
    ));
}

/// Winner ids below this are exact as `f32` (see [`RunIds`]).
const MAX_EXACT_ID: u32 = 1 << 24;

/// The winner of each lane of a run (`NO_WINNER` where uncovered), also as
/// `f32` lanes (`NO_WINNER` as −1) when every id of the tile is below
/// [`MAX_EXACT_ID`], so that they compare four lanes per instruction and
/// exactly as the ids do.
struct RunIds {
    ids: [u32; ROW_LANES],
    lanes: Option<[Vec4; 2]>,
}

impl RunIds {
    #[inline(always)]
    fn new(ids: [u32; ROW_LANES], exact: bool) -> RunIds {
        let lane = |k: usize| ids[k] as i32 as f32;
        let lanes = exact.then(|| {
            [
                Vec4::new(lane(0), lane(1), lane(2), lane(3)),
                Vec4::new(lane(4), lane(5), lane(6), lane(7)),
            ]
        });
        RunIds { ids, lanes }
    }

    /// Bit `k` set where lane `k` is covered.
    #[inline(always)]
    fn covered(&self) -> u8 {
        match &self.lanes {
            Some([low, high]) => bits(low.cmpge(Vec4::ZERO), high.cmpge(Vec4::ZERO)),
            None => {
                let mut bits = 0u8;
                for (k, &id) in self.ids.iter().enumerate() {
                    bits |= u8::from(id != NO_WINNER) << k;
                }
                bits
            }
        }
    }

    /// The lanes whose winner is `id` (a winner, not `NO_WINNER`): as
    /// bits, and as a lane mask per half.
    #[inline(always)]
    fn equal(&self, id: u32) -> (u8, [BVec4A; 2]) {
        match &self.lanes {
            Some([low, high]) => {
                let value = Vec4::splat(id as f32);
                let halves = [low.cmpeq(value), high.cmpeq(value)];
                (bits(halves[0], halves[1]), halves)
            }
            None => {
                let mut bits = 0u8;
                for (k, &lane) in self.ids.iter().enumerate() {
                    bits |= u8::from(lane == id) << k;
                }
                (bits, [half_mask(bits, 0), half_mask(bits, 1)])
            }
        }
    }
}

/// Eight lanes' truth values as bits.
#[inline(always)]
fn bits(low: BVec4A, high: BVec4A) -> u8 {
    (low.bitmask() | high.bitmask() << 4) as u8
}

/// The four lanes `4h .. 4h + 4` of an 8-lane bit set as a lane mask.
#[inline(always)]
fn half_mask(bits: u8, h: usize) -> BVec4A {
    let b = bits >> (4 * h);
    BVec4A::new(b & 1 != 0, b & 2 != 0, b & 4 != 0, b & 8 != 0)
}

/// A primitive that won a pixel of the tile, with what its runs'
/// barycentrics need, set up once per tile.
struct RunPrim {
    triangle: u32,
    front: bool,
    edges: Edges,
    weights: Weights,
    /// Edge `i`'s values at lanes `0..4` relative to lane 0 (`k·step`,
    /// wrapping `i32`; `step` = one pixel in x), and `4·step`: used when
    /// [`Edges::small`].
    lane_offsets: [IVec4; 3],
    half_step: [i32; 3],
}

impl RunPrim {
    #[inline(always)]
    fn new(prim: Prim, clips: &[ClipInfo], positions: &[Vec4], triangles: &[[u32; 3]]) -> RunPrim {
        let [a, b, c] = triangles[prim.triangle as usize];
        let original_w = [
            positions[a as usize].w,
            positions[b as usize].w,
            positions[c as usize].w,
        ];
        let edges = Edges::new(&prim, EdgeRule::TopLeft);
        let weights = Weights::new(&prim, clips, original_w);
        let step = edges.a.map(|a| (a << crate::setup::SUBPIXEL_BITS) as i32);
        RunPrim {
            triangle: prim.triangle,
            front: front_facing(&prim),
            edges,
            weights,
            lane_offsets: step.map(|s| IVec4::new(0, s, s.wrapping_mul(2), s.wrapping_mul(3))),
            half_step: step.map(|s| s.wrapping_mul(4)),
        }
    }

    /// The edge values of lanes `k = 0..8` of the run at `(x0, y)`,
    /// `E(x0 + k, y)` exactly, as `f32` (`[edge][half]`): four lanes per
    /// conversion when every covered lane's value fits an `i32` (`small`;
    /// wrapping `i32` stepping is exact there, and `i32 → f32` rounds as
    /// `i64 → f32` does), else one `i64` at a time. Lanes outside the
    /// primitive may be garbage; the caller drops them.
    #[inline(always)]
    fn edge_lanes(&self, x0: u32, y: u32) -> [[Vec4; 2]; 3] {
        let e0 = self.edges.at_pixel(x0, y);
        let mut out = [[Vec4::ZERO; 2]; 3];
        if self.edges.small {
            for i in 0..3 {
                let low = IVec4::splat(e0[i] as i32).wrapping_add(self.lane_offsets[i]);
                let high = low.wrapping_add(IVec4::splat(self.half_step[i]));
                out[i] = [low.as_vec4(), high.as_vec4()];
            }
        } else {
            let step = self.edges.a.map(|a| a << crate::setup::SUBPIXEL_BITS);
            for i in 0..3 {
                let lane = |k: i64| (e0[i] + step[i] * k) as f32;
                out[i] = [
                    Vec4::new(lane(0), lane(1), lane(2), lane(3)),
                    Vec4::new(lane(4), lane(5), lane(6), lane(7)),
                ];
            }
        }
        out
    }

    /// The perspective-correct barycentrics of lanes `0..8` of the run at
    /// `(x0, y)` (exact at the lanes this primitive covers).
    #[inline(always)]
    fn barycentric8(&self, x0: u32, y: u32) -> RowWeights {
        self.weights
            .barycentric8(self.edge_lanes(x0, y), Interpolation::Perspective)
    }
}

/// One run of [`resolve_tile`]: its winners (`ids`, `NO_WINNER` where
/// uncovered; `mask` the covered lanes, at least one).
struct Run<'a> {
    ids: &'a RunIds,
    mask: u8,
    x0: u32,
    y: u32,
    /// The tile depth buffer's values of the run, when it holds each
    /// pixel's winner's depth (depth writes on).
    depths: Option<&'a [f32]>,
    reads_depth: bool,
    reads_barycentrics: bool,
}

impl Run<'_> {
    /// The run as the resolve stage sees it.
    #[inline(always)]
    fn visible_row(&self, table: &mut RunTable<'_>) -> VisibleRow {
        let (mask, x0, y) = (self.mask, self.x0, self.y);
        let first_lane = mask.trailing_zeros() as usize;
        let first_id = self.ids.ids[first_lane];
        // A primitive's triangle, facing and (when the stage reads them)
        // barycentrics at the run's lanes.
        let mut lookup = |id: u32| -> (u32, bool, Option<RowWeights>) {
            if self.reads_barycentrics {
                let p = table.get(id);
                (p.triangle, p.front, Some(p.barycentric8(x0, y)))
            } else {
                let p = table.prim(id);
                (p.triangle, front_facing(&p), None)
            }
        };
        let (first_triangle, first_front, first_weights) = lookup(first_id);
        // The first primitive's evaluation fills every lane; each other
        // primitive of the run replaces the lanes it won.
        let mut barycentric = first_weights.unwrap_or([[Vec4::ZERO; 2]; 3]);
        let mut triangle = [first_triangle; ROW_LANES];
        let (first_group, _) = self.ids.equal(first_id);
        let mut front = if first_front { 0xff } else { 0 };
        let mut todo = mask & !first_group;
        let one_triangle = todo == 0;
        while todo != 0 {
            let id = self.ids.ids[todo.trailing_zeros() as usize];
            let (group, keep) = self.ids.equal(id);
            let (other_triangle, other_front, other_weights) = lookup(id);
            if let Some(lanes) = other_weights {
                for (merged, own) in barycentric.iter_mut().zip(&lanes) {
                    for h in 0..2 {
                        merged[h] = Vec4::select(keep[h], own[h], merged[h]);
                    }
                }
            }
            for (k, t) in triangle.iter_mut().enumerate() {
                if group & (1 << k) != 0 {
                    *t = other_triangle;
                }
            }
            if other_front {
                front |= group;
            } else {
                front &= !group;
            }
            todo &= !group;
        }
        let mut depth = [0.0f32; ROW_LANES];
        if self.reads_depth {
            match self.depths {
                // Copied whole (a lane-by-lane copy stalls on store
                // forwarding); uncovered lanes are replaced below.
                Some(d) => match d.first_chunk::<ROW_LANES>() {
                    Some(d) => depth = *d,
                    None => depth[..d.len()].copy_from_slice(d),
                },
                None => {
                    for (k, d) in depth.iter_mut().enumerate() {
                        if mask & (1 << k) != 0 {
                            let id = self.ids.ids[k];
                            *d = crate::raster::depth_at(&table.prim(id), x0 + k as u32, y);
                        }
                    }
                }
            }
            #[cfg(debug_assertions)]
            for (k, d) in depth.iter().enumerate() {
                if mask & (1 << k) != 0 {
                    let prim = table.prim(self.ids.ids[k]);
                    let expected = crate::raster::depth_at(&prim, x0 + k as u32, y);
                    debug_assert_eq!(d.to_bits(), expected.to_bits());
                }
            }
        }
        if mask != 0xff {
            // Uncovered lanes copy the first covered one (their triangle
            // already is the first primitive's).
            let (h, j) = (first_lane / 4, first_lane % 4);
            for half in 0..2 {
                let keep = half_mask(mask, half);
                for vertex in &mut barycentric {
                    let fill = Vec4::splat(vertex[h][j]);
                    vertex[half] = Vec4::select(keep, vertex[half], fill);
                }
            }
            let fill = depth[first_lane];
            for (k, d) in depth.iter_mut().enumerate() {
                if mask & (1 << k) == 0 {
                    *d = fill;
                }
            }
            if front & (1 << first_lane) != 0 {
                front |= !mask;
            } else {
                front &= mask;
            }
        }
        VisibleRow {
            mask,
            one_triangle,
            triangle,
            barycentric,
            depth,
            front_facing: front,
        }
    }
}

#[cfg(test)]
mod run_id_tests {
    //! [`RunIds`]' four-lane `f32` comparisons against the per-lane `u32`
    //! ones.

    use super::*;

    /// Eight lanes drawn from a few ids near `base` (and `NO_WINNER`), by a
    /// fixed-seed xorshift.
    fn runs(base: u32, seed: u64) -> Vec<[u32; ROW_LANES]> {
        let mut state = seed;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        (0..2000)
            .map(|_| {
                [0; ROW_LANES].map(|_| match next() % 5 {
                    0 => NO_WINNER,
                    k => base + (k as u32 - 1),
                })
            })
            .collect()
    }

    /// Both forms' `covered` and `equal` (for every winner in the run).
    fn agree(ids: [u32; ROW_LANES]) -> bool {
        let (lanes, scalar) = (RunIds::new(ids, true), RunIds::new(ids, false));
        let bits = |m: [BVec4A; 2]| super::bits(m[0], m[1]);
        lanes.covered() == scalar.covered()
            && ids.iter().filter(|&&id| id != NO_WINNER).all(|&id| {
                let (a, b) = (lanes.equal(id), scalar.equal(id));
                a.0 == b.0 && bits(a.1) == a.0 && bits(b.1) == b.0
            })
    }

    #[test]
    fn lanes_compare_as_the_ids_do_below_the_exact_limit() {
        for base in [0, 1000, MAX_EXACT_ID - 4] {
            assert!(runs(base, 7).into_iter().all(agree), "base {base}");
        }
        // The scalar form really is the per-lane truth.
        let ids = [3, NO_WINNER, 3, 4, 4, NO_WINNER, 5, 3];
        let scalar = RunIds::new(ids, false);
        assert_eq!(scalar.covered(), 0b1101_1101);
        assert_eq!(scalar.equal(3).0, 0b1000_0101);
    }

    #[test]
    fn above_the_limit_the_f32_lanes_would_merge_ids() {
        // Negative test: 2^24 + 1 rounds to 2^24 as an `f32`, so without the
        // guard two winners would share one lane mask.
        let ids = [MAX_EXACT_ID, MAX_EXACT_ID + 1, 0, 0, 0, 0, 0, 0];
        assert!(!agree(ids));
        assert!(MAX_EXACT_ID as f32 == (MAX_EXACT_ID + 1) as f32);
    }
}
