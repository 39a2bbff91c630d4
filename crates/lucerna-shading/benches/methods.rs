//! Frame time of each shading method on the three anchor spheres (528, 80k
//! and 1M triangles) at 1920 × 1080, on 1 and 2 threads.
//!
//! `cargo bench -p lucerna-shading --bench methods`
//!
//! Each iteration renders into the previous iteration's frame
//! (`render_into`, as the CLI's `--frames` does): every pixel is written
//! anew, but the 8 MB output is not reallocated and zero-filled per frame.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use lucerna_shading::bench_scenes::AnchorSphere;
use lucerna_shading::{Frame, Method, render_into};

fn methods(c: &mut Criterion) {
    let mut group = c.benchmark_group("frame_1920x1080");
    group.sample_size(10);
    for sphere in AnchorSphere::ALL {
        let scene = sphere.scene();
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("thread pool");
            for method in Method::ALL {
                let options = sphere.options(method);
                let id = BenchmarkId::new(format!("{method}/{threads}t"), sphere.name());
                group.bench_with_input(id, &options, |b, options| {
                    let mut frame = Frame::default();
                    pool.install(|| b.iter(|| render_into(&scene, options, &mut frame)));
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, methods);
criterion_main!(benches);
