//! [`Rasterizer`]: the draw calls, tile scheduling and per-tile passes.

use glam::{Vec3, Vec4};
use std::sync::Mutex;

use rayon::prelude::*;

use crate::buffer::Buffer2d;
use crate::raster::{
    EdgeRule, Edges, TILE_PIXELS, TileRect, Weights, front_facing, raster_prim, with_depth_test,
};
use crate::setup::{
    CHUNK, Chunk, Prim, ProjectedVertex, SetupState, TILE_H, TILE_W, Viewport, build_chunk,
    project_vertex,
};
use crate::types::{
    ClipVertex, DepthTest, DrawStats, Fragment, FragmentShader, Interpolation, ProvokingVertex,
    RasterConfig, Visible,
};
use crate::varying::Varying;

const NO_WINNER: u32 = u32::MAX;

/// A configured rasterizer. Cheap to create. Between draw calls it keeps
/// its setup and binning allocations for reuse (behind a mutex; concurrent
/// draws on one rasterizer are fine, the loser just allocates afresh).
pub struct Rasterizer {
    config: RasterConfig,
    rule: EdgeRule,
    cache: Mutex<Cache>,
}

/// Reusable allocations of the setup and binning stages.
#[derive(Default)]
struct Cache {
    projected: Vec<ProjectedVertex>,
    chunks: Vec<Chunk>,
}

impl Clone for Rasterizer {
    fn clone(&self) -> Rasterizer {
        Rasterizer {
            config: self.config,
            rule: self.rule,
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

/// Splits a row-major frame into per-tile lists of row segments.
fn split_tiles<'a, P>(buf: &'a mut [P], vp: &Viewport) -> Vec<Vec<&'a mut [P]>> {
    let mut tiles: Vec<Vec<&'a mut [P]>> = (0..vp.tile_count())
        .map(|_| Vec::with_capacity(TILE_H as usize))
        .collect();
    for (y, row) in buf.chunks_mut(vp.width as usize).enumerate() {
        let base = (y / TILE_H as usize) * vp.tiles_x as usize;
        for (tx, seg) in row.chunks_mut(TILE_W as usize).enumerate() {
            tiles[base + tx].push(seg);
        }
    }
    tiles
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
            f(c as u32, chunk, i, &chunk.prims[i as usize]);
        }
    }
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

impl Rasterizer {
    /// A rasterizer with the given fixed-function state.
    pub fn new(config: RasterConfig) -> Rasterizer {
        Rasterizer {
            config,
            rule: EdgeRule::TopLeft,
            cache: Mutex::default(),
        }
    }

    /// The fixed-function state.
    pub fn config(&self) -> &RasterConfig {
        &self.config
    }

    /// Test builds: the same rasterizer with a deliberately broken edge rule.
    #[cfg(test)]
    pub(crate) fn with_rule(mut self, rule: EdgeRule) -> Rasterizer {
        self.rule = rule;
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
        (0..vertex_count)
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| project_vertex(position(i as u32), &s))
            .collect_into_vec(&mut projected);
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

    fn empty_stats(triangles: &[[u32; 3]]) -> DrawStats {
        DrawStats {
            triangles_submitted: triangles.len() as u64,
            ..DrawStats::default()
        }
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
        let mut stats = Self::empty_stats(triangles);
        let Some(vp) = Viewport::new(target.width(), target.height()) else {
            stats.triangles_culled = stats.triangles_submitted;
            return stats;
        };
        let built = self.build(
            vp,
            vertices.len(),
            triangles,
            |i| vertices[i as usize].position,
            &mut stats,
        );
        let clear_depth = self.config.clear_depth;
        stats.fragments_shaded = split_tiles(target.as_mut_slice(), &vp)
            .into_par_iter()
            .enumerate()
            .map_init(
                || vec![clear_depth; TILE_PIXELS],
                |depth, (t, mut rows)| {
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
                        &mut rows,
                        depth,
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
        let mut stats = Self::empty_stats(triangles);
        let vp = Viewport::new(target.width(), target.height());
        let Some(vp) =
            vp.filter(|_| depth.width() == target.width() && depth.height() == target.height())
        else {
            stats.triangles_culled = stats.triangles_submitted;
            return stats;
        };
        let built = self.build(
            vp,
            vertices.len(),
            triangles,
            |i| vertices[i as usize].position,
            &mut stats,
        );
        if target.as_slice().is_empty() {
            return stats;
        }
        let colour_tiles = split_tiles(target.as_mut_slice(), &vp);
        let depth_tiles = split_tiles(depth.as_mut_slice(), &vp);
        stats.fragments_shaded = colour_tiles
            .into_par_iter()
            .zip(depth_tiles)
            .enumerate()
            .map_init(
                || vec![0.0f32; TILE_PIXELS],
                |depth, (t, (mut colour_rows, mut depth_rows))| {
                    load_tile(&depth_rows, depth);
                    let n = self.shade_tile(
                        &built.chunks,
                        t,
                        &vp,
                        vertices,
                        triangles,
                        shader,
                        &mut colour_rows,
                        depth,
                    );
                    store_tile(&mut depth_rows, depth);
                    n
                },
            )
            .sum();
        stats
    }

    /// Depth only (a z pre-pass or shadow map): every pixel's depth is
    /// cleared to [`RasterConfig::clear_depth`], then the triangles are
    /// drawn. `fragments_shaded` stays 0 (there is no fragment stage).
    pub fn draw_depth(
        &self,
        positions: &[Vec4],
        triangles: &[[u32; 3]],
        depth: &mut Buffer2d<f32>,
    ) -> DrawStats {
        let mut stats = Self::empty_stats(triangles);
        let Some(vp) = Viewport::new(depth.width(), depth.height()) else {
            stats.triangles_culled = stats.triangles_submitted;
            return stats;
        };
        let built = self.build(
            vp,
            positions.len(),
            triangles,
            |i| positions[i as usize],
            &mut stats,
        );
        let clear_depth = self.config.clear_depth;
        let cfg = self.config;
        split_tiles(depth.as_mut_slice(), &vp)
            .into_par_iter()
            .enumerate()
            .for_each_init(
                || vec![clear_depth; TILE_PIXELS],
                |tile, (t, mut rows)| {
                    if tile_is_empty(&built.chunks, t) {
                        for row in rows.iter_mut() {
                            row.fill(clear_depth);
                        }
                        return;
                    }
                    tile.fill(clear_depth);
                    let rect = tile_rect(&vp, t);
                    for_each_prim(&built.chunks, t, |_, _, _, p| {
                        let e = Edges::new(p, self.rule);
                        with_depth_test!(cfg.depth_test, T => raster_prim::<T, _>(p, &e, &rect, &vp, self.rule, tile, cfg.depth_write, |_, _, _, _, _| true));
                    });
                    store_tile(&mut rows, tile);
                },
            );
        stats
    }

    /// Draws the primitives of one tile with the fragment shader; returns the
    /// number of shader calls.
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
    ) -> u64 {
        let cfg = &self.config;
        let rect = tile_rect(vp, t);
        let mut count = 0u64;
        for_each_prim(chunks, t, |_, chunk, _, p| {
            let interpolate = size_of::<V>() != 0 && cfg.interpolation != Interpolation::Flat;
            // Setup only emits triangles whose indices are in range. Nothing
            // is fetched for a zero-sized varying (flat shading's `()`), and
            // the interpolation weights only when they are used.
            let (values, weights) = if size_of::<V>() == 0 {
                ([vertices[0].varying; 3], Weights::UNUSED)
            } else {
                let vs = triangles[p.triangle as usize].map(|i| vertices[i as usize]);
                let weights = if interpolate {
                    Weights::new(p, &chunk.clips, vs.map(|v| v.position.w))
                } else {
                    Weights::UNUSED
                };
                (vs.map(|v| v.varying), weights)
            };
            let flat = match cfg.provoking_vertex {
                ProvokingVertex::First => values[0],
                ProvokingVertex::Last => values[2],
            };
            let front = front_facing(p);
            let e = Edges::new(p, self.rule);
            with_depth_test!(cfg.depth_test, T => raster_prim::<T, _>(
                p,
                &e,
                &rect,
                vp,
                self.rule,
                depth,
                                cfg.depth_write,
                #[inline(always)]
                |idx, x, y, z, edges| {
                    // Every stepping path must hand over exactly the values a
                    // full evaluation gives (checked across the whole test
                    // suite, which runs with debug assertions).
                    debug_assert_eq!(edges, e.at_pixel(x, y));
                    count += 1;
                    let varying = if interpolate {
                        V::weighted_sum(values, weights.barycentric(&edges, cfg.interpolation))
                    } else {
                        flat
                    };
                    let fragment = Fragment {
                        x,
                        y,
                        depth: z,
                        varying,
                        triangle: p.triangle,
                        front_facing: front,
                    };
                    match shader.shade(&fragment) {
                        Some(c) => {
                            colour[idx / TILE_W as usize][idx % TILE_W as usize] = c;
                            true
                        }
                        None => false,
                    }
                },
            ));
        });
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
        let mut stats = Self::empty_stats(triangles);
        let Some(vp) = Viewport::new(target.width(), target.height()) else {
            stats.triangles_culled = stats.triangles_submitted;
            return stats;
        };
        let built = self.build(
            vp,
            positions.len(),
            triangles,
            |i| positions[i as usize],
            &mut stats,
        );
        let cfg = self.config;
        stats.fragments_shaded = split_tiles(target.as_mut_slice(), &vp)
            .into_par_iter()
            .enumerate()
            .map_init(
                || {
                    (
                        vec![0.0f32; TILE_PIXELS],
                        vec![NO_WINNER; TILE_PIXELS],
                        Vec::<(u32, u32)>::new(),
                    )
                },
                |(depth, winner, refs), (t, mut rows)| {
                    if tile_is_empty(&built.chunks, t) {
                        for row in rows.iter_mut() {
                            row.fill(background);
                        }
                        return 0;
                    }
                    depth.fill(cfg.clear_depth);
                    winner.fill(NO_WINNER);
                    refs.clear();
                    let rect = tile_rect(&vp, t);
                    for_each_prim(&built.chunks, t, |c, _, i, p| {
                        let id = refs.len() as u32;
                        let mut used = false;
                        let e = Edges::new(p, self.rule);
                        with_depth_test!(cfg.depth_test, T => raster_prim::<T, _>(
                            p,
                            &e,
                            &rect,
                            &vp,
                            self.rule,
                            depth,
                                                        cfg.depth_write,
                            |idx, _, _, _, _| {
                                winner[idx] = id;
                                used = true;
                                true
                            },
                        ));
                        if used {
                            refs.push((c, i));
                        }
                    });
                    resolve_tile(
                        &built.chunks,
                        refs,
                        winner,
                        &rect,
                        positions,
                        triangles,
                        resolve,
                        background,
                        &mut rows,
                    )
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

/// The resolve half of a deferred tile; returns the number of resolve calls.
fn resolve_tile<P: Copy, R: Fn(u32, u32, &Visible) -> P>(
    chunks: &[Chunk],
    refs: &[(u32, u32)],
    winner: &[u32],
    rect: &TileRect,
    positions: &[Vec4],
    triangles: &[[u32; 3]],
    resolve: &R,
    background: P,
    rows: &mut [&mut [P]],
) -> u64 {
    let mut count = 0u64;
    let mut last = NO_WINNER;
    let mut cached: Option<(&Prim, Edges, Weights)> = None;
    // The edge values of `cached` at (`next_x`, y): stepped along the row
    // while the winner stays the same (exact integers, the same values as
    // `Edges::at_pixel`).
    let mut next_x;
    let mut stepped = [0i64; 3];
    for (r, row) in rows.iter_mut().enumerate() {
        let y = rect.y0 + r as u32;
        next_x = u32::MAX;
        for (c, out) in row.iter_mut().enumerate() {
            let w = winner[r * TILE_W as usize + c];
            if w == NO_WINNER {
                *out = background;
                continue;
            }
            if w != last || cached.is_none() {
                next_x = u32::MAX;
                let (ci, pi) = refs[w as usize];
                let chunk = &chunks[ci as usize];
                let p = &chunk.prims[pi as usize];
                let tri = triangles[p.triangle as usize];
                let ws = tri.map(|i| positions[i as usize].w);
                cached = Some((
                    p,
                    Edges::new(p, EdgeRule::TopLeft),
                    Weights::new(p, &chunk.clips, ws),
                ));
                last = w;
            }
            let Some((p, edges, weights)) = &cached else {
                continue;
            };
            let x = rect.x0 + c as u32;
            let e = if x == next_x {
                stepped
            } else {
                edges.at_pixel(x, y)
            };
            stepped = [0, 1, 2].map(|i| e[i] + (edges.a[i] << crate::setup::SUBPIXEL_BITS));
            next_x = x + 1;
            let b = weights.barycentric(&e, Interpolation::Perspective);
            let visible = Visible {
                triangle: p.triangle,
                barycentric: Vec3::from_array(b),
                depth: crate::raster::depth_at(p, x, y),
                front_facing: front_facing(p),
            };
            *out = resolve(x, y, &visible);
            count += 1;
        }
    }
    count
}
