//! Terrain benchmarks: synthesis and fit of a 1024 × 1024 patch, single thread.
//!
//! Run with `cargo bench --bench terrain`; the figures are in README.md.

use criterion::{Criterion, criterion_group, criterion_main};
use rover_opt::terrain::{Band, FbmParams, FitOptions, GridSpec, fit, generate};

fn terrain(c: &mut Criterion) {
    let p = FbmParams::new(0.33, 0.0035, Band::ALL).unwrap();
    let g = GridSpec::new(1024, 1024, 1.0, 1.0).unwrap();
    let mut group = c.benchmark_group("terrain");
    group.sample_size(20);
    group.bench_function("generate 1024x1024", |b| b.iter(|| generate(&p, &g, 7)));
    let map = generate(&p, &g, 7);
    group.bench_function("fit 1024x1024", |b| {
        b.iter(|| fit(&map, &FitOptions::default()).unwrap())
    });
    group.finish();
}

criterion_group!(benches, terrain);
criterion_main!(benches);
