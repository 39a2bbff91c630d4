//! The per-tile row lists (`split_tiles` on reused storage) against the
//! per-tile vectors they replace, and the reuse of their allocation.

use glam::Vec4;
use rayon::prelude::*;

use crate::rasterizer::split_tiles;
use crate::setup::{TILE_H, TILE_W, Viewport};
use crate::{Buffer2d, Fragment, RasterConfig, Rasterizer};

/// The session-8 split: one vector of row segments per tile. `transposed`
/// (the broken variant): tiles numbered column by column.
fn reference(buf: &mut [u32], vp: &Viewport, transposed: bool) -> Vec<Vec<Vec<u32>>> {
    let mut tiles: Vec<Vec<Vec<u32>>> = vec![Vec::new(); vp.tile_count()];
    for (y, row) in buf.chunks_mut(vp.width as usize).enumerate() {
        let ty = y / TILE_H as usize;
        for (tx, seg) in row.chunks_mut(TILE_W as usize).enumerate() {
            let t = if transposed {
                tx * vp.tiles_y as usize + ty
            } else {
                ty * vp.tiles_x as usize + tx
            };
            tiles[t].push(seg.to_vec());
        }
    }
    tiles
}

#[test]
fn tile_rows_are_the_per_tile_row_segments() {
    for (w, h) in [
        (1, 1),
        (64, 64),
        (65, 63),
        (128, 129),
        (333, 217),
        (1920, 1080),
        (7, 300),
    ] {
        let vp = Viewport::new(w, h).expect("viewport");
        // Every pixel holds its own index.
        let mut buf: Vec<u32> = (0..w * h).collect();
        let expected = reference(&mut buf.clone(), &vp, false);
        let got: Vec<Vec<Vec<u32>>> = split_tiles(&mut Vec::new(), &mut buf, &vp)
            .map(|tile| tile.iter().map(|seg| seg.to_vec()).collect())
            .collect();
        assert_eq!(got, expected, "{w}x{h}");
        if vp.tiles_x > 1 && vp.tiles_y > 1 {
            assert_ne!(got, reference(&mut buf.clone(), &vp, true), "{w}x{h}");
        }
        // The segments are the target's memory: writes through them land.
        split_tiles(&mut Vec::new(), &mut buf, &vp)
            .enumerate()
            .for_each(|(t, tile)| tile.iter_mut().for_each(|seg| seg.fill(t as u32)));
        for y in 0..h {
            for x in 0..w {
                let t = (y / TILE_H) * vp.tiles_x + x / TILE_W;
                assert_eq!(buf[(y * w + x) as usize], t);
            }
        }
    }
}

#[test]
fn draw_calls_reuse_the_row_lists_allocation() {
    let raster = Rasterizer::new(RasterConfig::default());
    let positions = [
        Vec4::new(-1.0, -1.0, 0.0, 1.0),
        Vec4::new(1.0, -1.0, 0.0, 1.0),
        Vec4::new(0.0, 1.0, 0.0, 1.0),
    ];
    let vertices: Vec<_> = positions
        .iter()
        .map(|&position| crate::ClipVertex {
            position,
            varying: (),
        })
        .collect();
    let shader = |_: &Fragment<()>| Some(1u8);
    let mut target = Buffer2d::new(300, 200, 0u8);
    assert!(raster.cached_row_lists().is_empty());
    raster.draw(&vertices, &[[0, 1, 2]], &shader, 0, &mut target);
    let first = raster.cached_row_lists();
    assert_eq!(first.len(), 1);
    assert!(first[0].1 >= 200 * 5, "{first:?}");
    for _ in 0..3 {
        raster.draw(&vertices, &[[0, 1, 2]], &shader, 0, &mut target);
        raster.draw_depth(&positions, &[[0, 1, 2]], &mut Buffer2d::new(300, 200, 1.0));
        assert_eq!(raster.cached_row_lists(), first);
    }
    // A smaller target keeps the larger allocation.
    raster.draw(
        &vertices,
        &[[0, 1, 2]],
        &shader,
        0,
        &mut Buffer2d::new(30, 20, 0u8),
    );
    assert_eq!(raster.cached_row_lists(), first);
    assert!(target.as_slice().iter().filter(|&&p| p == 1).count() > 10_000);
}
