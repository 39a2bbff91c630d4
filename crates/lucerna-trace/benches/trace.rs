//! Ray-casting cost per sample: the analytic protocol sphere and a
//! 100k-triangle mesh sphere, one thread, 1 sample per pixel.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use lucerna_mesh::shapes;
use lucerna_trace::{TraceOptions, Tracer, protocol};

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let mut group = c.benchmark_group("ns_per_sample");
    let size = 128;
    let options = TraceOptions {
        width: size,
        height: size,
        samples_per_axis: 1,
        ..TraceOptions::default()
    };
    group.throughput(Throughput::Elements(u64::from(size * size)));
    let analytic = protocol::analytic_sphere();
    group.bench_function("analytic_sphere", |b| {
        b.iter(|| pool.install(|| analytic.render(&options).expect("valid options")));
    });
    // 2·slices·(stacks − 1) = 100,000 triangles at 250 × 201.
    for (name, slices, stacks) in [("mesh_10k", 100, 51), ("mesh_100k", 250, 201)] {
        let mesh = shapes::uv_sphere(1.0, slices, stacks);
        let tracer = Tracer::from_scene(&protocol::mesh_scene(mesh), 1.0).expect("valid scene");
        group.bench_function(name, |b| {
            b.iter(|| pool.install(|| tracer.render(&options).expect("valid options")));
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
