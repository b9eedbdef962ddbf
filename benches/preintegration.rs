//! Pre-integration table build time at the default 128 x 128 x 64 and at 256 x 256 x 128.
//! Run: cargo bench --bench preintegration

use criterion::{criterion_group, criterion_main, Criterion};
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::{PreintegrationTable, TransferFunction};

fn bench(c: &mut Criterion) {
    // A transfer function with structure: viridis colours, an opacity spike and a ramp.
    let color = [(0.0, [0.267, 0.005, 0.329]), (0.25, [0.254, 0.265, 0.530]), (0.5, [0.128, 0.567, 0.551]), (0.75, [0.478, 0.821, 0.319]), (1.0, [0.993, 0.906, 0.144])];
    let opacity = [(0.0, 0.0), (0.3, 0.05), (0.35, 0.9), (0.4, 0.05), (1.0, 0.6)];
    let tf = TransferFunction::new(&color, &opacity, 0.05).unwrap();
    let mut group = c.benchmark_group("preintegration_table");
    group.sample_size(20);
    for size in [TableSize::default(), TableSize { scalar: 256, length: 128 }] {
        group.bench_function(format!("{}x{}x{}", size.scalar, size.scalar, size.length), |b| {
            b.iter(|| PreintegrationTable::build(&tf, (0.0, 1.0), 0.1, size).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
