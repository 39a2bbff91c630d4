//! The deferred resolve's eight-lane runs ([`VisibleRow`]) against the
//! forward pass: every covered lane carries the nearest forward fragment's
//! barycentrics, depth, triangle and facing bit for bit (the forward pass
//! interpolates one-hot vertex values, so its varying is its barycentrics),
//! the uncovered lanes copy a covered one, and `one_triangle` says what it
//! means. A resolve that reads its lanes shifted by one is caught.

use std::sync::Mutex;

use glam::{Vec3, Vec4};

use super::support::{Rng, random_centre, random_vertex};
use crate::{
    Buffer2d, ClipVertex, CullMode, DepthTest, Fragment, RasterConfig, Rasterizer, Resolve,
    Visible, VisibleRow,
};

/// What a pixel records: barycentric bits, depth bits, triangle, facing.
type Record = Option<([u32; 3], u32, u32, bool)>;

fn record(barycentric: Vec3, depth: f32, triangle: u32, front: bool) -> Record {
    Some((
        barycentric.to_array().map(f32::to_bits),
        depth.to_bits(),
        triangle,
        front,
    ))
}

/// Random triangles in perspective, as in `paths.rs`: tiny to very large
/// (the `i64` edge lanes), some through the near plane (clipped pieces),
/// both windings; the varying is one-hot per vertex.
fn scene(seed: u64, count: usize) -> (Vec<ClipVertex<Vec3>>, Vec<[u32; 3]>) {
    let mut rng = Rng::new(seed);
    let mut vertices = Vec::new();
    for t in 0..count {
        let size = [0.01, 0.1, 0.6, 3.0][t % 4];
        let centre = random_centre(&mut rng);
        for one_hot in [Vec3::X, Vec3::Y, Vec3::Z] {
            let position = random_vertex(&mut rng, centre, size);
            vertices.push(ClipVertex {
                position,
                varying: one_hot,
            });
        }
    }
    let triangles = crate::sequential_triangles(vertices.len());
    (vertices, triangles)
}

/// Records each covered lane of every run, reading lane `k` from lane
/// `k ^ shift` (`shift` 0: the right lane; 1: the broken variant), and
/// checks the run's own invariants.
struct Recorder {
    shift: usize,
    violations: Mutex<Vec<String>>,
    /// Runs with `one_triangle` false and true.
    runs: Mutex<[u64; 2]>,
}

impl Recorder {
    fn new(shift: usize) -> Recorder {
        Recorder {
            shift,
            violations: Mutex::default(),
            runs: Mutex::default(),
        }
    }

    /// Panics with the first few run invariants that did not hold.
    fn assert_no_violations(self) {
        let violations = self.violations.into_inner().unwrap();
        assert!(
            violations.is_empty(),
            "{:?}",
            &violations[..5.min(violations.len())]
        );
    }
}

impl Resolve<Record> for Recorder {
    fn resolve(&self, _x: u32, _y: u32, v: &Visible) -> Record {
        record(v.barycentric, v.depth, v.triangle, v.front_facing)
    }

    fn resolve_row(&self, x: u32, y: u32, row: &VisibleRow, out: &mut [Record]) {
        let covered: Vec<usize> = (0..8).filter(|k| row.mask & (1 << k) != 0).collect();
        let lane = |k: usize| {
            let v = row.visible(k);
            record(v.barycentric, v.depth, v.triangle, v.front_facing)
        };
        let mut violations = Vec::new();
        if !x.is_multiple_of(8) || covered.is_empty() || covered.iter().any(|&k| k >= out.len()) {
            violations.push(format!("run ({x}, {y}): mask {:#x}", row.mask));
        }
        let same = covered
            .iter()
            .all(|&k| row.triangle[k] == row.triangle[covered[0]]);
        // A clipped triangle's pieces are separate primitives: runs on
        // several of them may say `false` on one triangle.
        if row.one_triangle && !same {
            violations.push(format!("run ({x}, {y}): one_triangle on several"));
        }
        self.runs.lock().unwrap()[usize::from(row.one_triangle)] += 1;
        for k in (0..8).filter(|k| row.mask & (1 << k) == 0) {
            if !covered.iter().any(|&c| lane(c) == lane(k)) {
                violations.push(format!("run ({x}, {y}): uncovered lane {k} copies none"));
            }
        }
        if !violations.is_empty() {
            self.violations.lock().unwrap().extend(violations);
        }
        for &k in &covered {
            out[k] = lane(k ^ self.shift);
        }
    }
}

fn configs() -> Vec<RasterConfig> {
    [
        (DepthTest::Less, CullMode::None, true),
        (DepthTest::Less, CullMode::None, false),
        (DepthTest::GreaterEqual, CullMode::Back, true),
    ]
    .map(|(depth_test, cull, depth_write)| RasterConfig {
        depth_test,
        cull,
        depth_write,
        clear_depth: if depth_test == DepthTest::GreaterEqual {
            0.0
        } else {
            1.0
        },
        ..RasterConfig::default()
    })
    .to_vec()
}

/// The forward pass's last passing fragment per pixel (the nearest, with
/// depth writes on) and the deferred resolve's runs through `recorder`.
fn both(
    config: RasterConfig,
    seed: u64,
    recorder: &impl Resolve<Record>,
) -> (Buffer2d<Record>, Buffer2d<Record>) {
    let (vertices, triangles) = scene(seed, 120);
    let positions: Vec<Vec4> = vertices.iter().map(|v| v.position).collect();
    let mut forward = Buffer2d::new(333, 217, None);
    Rasterizer::new(config).draw(
        &vertices,
        &triangles,
        &|f: &Fragment<Vec3>| Some(record(f.varying, f.depth, f.triangle, f.front_facing)),
        None,
        &mut forward,
    );
    let mut deferred = Buffer2d::new(333, 217, None);
    Rasterizer::new(config).draw_deferred_x4(&positions, &triangles, recorder, None, &mut deferred);
    (forward, deferred)
}

fn differing(a: &Buffer2d<Record>, b: &Buffer2d<Record>) -> usize {
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .filter(|(x, y)| x != y)
        .count()
}

#[test]
fn runs_carry_the_nearest_forward_fragment_bit_for_bit() {
    for seed in 1..4 {
        for config in configs() {
            let recorder = Recorder::new(0);
            let (forward, deferred) = both(config, seed, &recorder);
            let covered = forward.as_slice().iter().filter(|p| p.is_some()).count();
            assert!(covered > 10_000, "{covered}");
            let [mixed, one] = *recorder.runs.lock().unwrap();
            assert!(
                mixed > 100 && one > 1000,
                "{mixed} mixed, {one} one-triangle runs"
            );
            recorder.assert_no_violations();
            assert_eq!(differing(&forward, &deferred), 0, "seed {seed} {config:?}");
            // The default `resolve_row` (four-lane groups of `Visible`s,
            // then `resolve` per lane) gives the same records.
            let (vertices, triangles) = scene(seed, 120);
            let positions: Vec<Vec4> = vertices.iter().map(|v| v.position).collect();
            let mut per_pixel = Buffer2d::new(333, 217, None);
            Rasterizer::new(config).draw_deferred(
                &positions,
                &triangles,
                &|_, _, v: &Visible| record(v.barycentric, v.depth, v.triangle, v.front_facing),
                None,
                &mut per_pixel,
            );
            assert_eq!(
                differing(&per_pixel, &deferred),
                0,
                "seed {seed} {config:?}"
            );
        }
    }
}

#[test]
fn a_shifted_lane_is_caught() {
    // Negative test: reading each lane from its neighbour changes many
    // pixels, so the comparison above can fail.
    let recorder = Recorder::new(1);
    let (forward, deferred) = both(RasterConfig::default(), 1, &recorder);
    assert!(differing(&forward, &deferred) > 1000);
}

/// A [`Recorder`] behind a resolve stage that does not read depth
/// ([`Resolve::reads_depth`] false).
struct WithoutDepth<'a>(&'a Recorder);

impl Resolve<Record> for WithoutDepth<'_> {
    fn resolve(&self, x: u32, y: u32, v: &Visible) -> Record {
        self.0.resolve(x, y, v)
    }

    fn reads_depth(&self) -> bool {
        false
    }

    fn resolve_row(&self, x: u32, y: u32, row: &VisibleRow, out: &mut [Record]) {
        self.0.resolve_row(x, y, row, out);
    }
}

/// `records` with every depth replaced by `0.0`.
fn without_depth(records: &Buffer2d<Record>) -> Vec<Record> {
    records
        .as_slice()
        .iter()
        .map(|r| r.map(|(b, _, t, f)| (b, 0.0f32.to_bits(), t, f)))
        .collect()
}

#[test]
fn runs_without_depth_carry_the_same_lanes_and_zero_depth() {
    for seed in 1..3 {
        for config in configs() {
            let recorder = Recorder::new(0);
            let (forward, deferred) = both(config, seed, &WithoutDepth(&recorder));
            recorder.assert_no_violations();
            assert_eq!(
                without_depth(&forward),
                deferred.as_slice(),
                "seed {seed} {config:?}"
            );
            // Negative test: a resolve that reads depth gets the real
            // depths, which the zero-depth comparison tells apart.
            let reading = Recorder::new(0);
            let (_, with_depth) = both(config, seed, &reading);
            let differ = without_depth(&forward)
                .iter()
                .zip(with_depth.as_slice())
                .filter(|(a, b)| a != b)
                .count();
            assert!(differ > 10_000, "{differ}");
        }
    }
}

/// A [`Recorder`] behind a resolve stage that reads neither depth nor
/// barycentrics (flat shading's case).
struct WithoutWeights<'a>(&'a Recorder);

impl Resolve<Record> for WithoutWeights<'_> {
    fn resolve(&self, x: u32, y: u32, v: &Visible) -> Record {
        self.0.resolve(x, y, v)
    }

    fn reads_depth(&self) -> bool {
        false
    }

    fn reads_barycentrics(&self) -> bool {
        false
    }

    fn resolve_row(&self, x: u32, y: u32, row: &VisibleRow, out: &mut [Record]) {
        self.0.resolve_row(x, y, row, out);
    }
}

#[test]
fn runs_without_weights_carry_the_same_triangles_and_facing() {
    let zero = 0.0f32.to_bits();
    for seed in 1..3 {
        for config in configs() {
            let recorder = Recorder::new(0);
            let (forward, deferred) = both(config, seed, &WithoutWeights(&recorder));
            recorder.assert_no_violations();
            let expected: Vec<Record> = forward
                .as_slice()
                .iter()
                .map(|r| r.map(|(_, _, t, f)| ([zero; 3], zero, t, f)))
                .collect();
            assert_eq!(expected, deferred.as_slice(), "seed {seed} {config:?}");
            // Negative test: a stage that reads the weights gets real ones,
            // which the zero-weight comparison tells apart.
            let differ = expected
                .iter()
                .zip(without_depth(&forward))
                .filter(|(a, b)| **a != *b)
                .count();
            assert!(differ > 10_000, "{differ}");
        }
    }
}
