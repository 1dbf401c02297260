//! Median cut on a 2048x1024 map: the summed-area table, then 256 lights.
//! Run with `cargo bench -p mediancut-core`; on one core the whole cut
//! should stay within a small multiple of reading the pixels once.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use mediancut_core::color::luminance;
use mediancut_core::envmap::EnvTransform;
use mediancut_core::lights::{CutOptions, Placement, cut_lights};
use mediancut_core::partition::{EnergyTable, partition};
use mediancut_core::sky::default_sky;

fn bench(c: &mut Criterion) {
    let map = default_sky(2048);
    let mut group = c.benchmark_group("2048x1024");
    group.bench_function("read the pixels once (luminance sum)", |b| {
        b.iter(|| {
            let sum: f32 = black_box(&map).texels().iter().map(|t| luminance(*t)).sum();
            black_box(sum)
        })
    });
    group.bench_function("summed-area table", |b| {
        b.iter(|| black_box(EnergyTable::new(black_box(&map))))
    });
    let table = EnergyTable::new(&map);
    group.bench_function("partition into 256 regions", |b| {
        b.iter(|| black_box(partition(black_box(&table), 256).unwrap()))
    });
    group.bench_function("median cut, 256 lights (table + partition + lights)", |b| {
        b.iter(|| {
            black_box(
                cut_lights(
                    black_box(&map),
                    &EnvTransform::default(),
                    &CutOptions {
                        lights: 256,
                        placement: Placement::Centroid,
                        ..Default::default()
                    },
                )
                .unwrap(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
