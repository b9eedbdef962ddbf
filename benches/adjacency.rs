//! Face adjacency build time and memory on generated structured grids (5 tets per cube) at 1M and 5M tets.
//! Run: cargo bench --bench adjacency

use criterion::{criterion_group, criterion_main, Criterion};
use tetvr::mesh::generate::{structured_grid, GridSplit};
use tetvr::FaceAdjacency;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("face_adjacency");
    group.sample_size(10);
    // 58^3 x 5 = 975,560 tets; 100^3 x 5 = 5,000,000 tets.
    for n in [58u32, 100] {
        let mesh = structured_grid([n, n, n], GridSplit::Five, |p| p.x as f32);
        let adj = FaceAdjacency::build(&mesh).unwrap();
        eprintln!(
            "{} tets: adjacency {:.2} bytes/tet (neighbours {} B/tet + boundary list), mesh {:.2} bytes/tet",
            mesh.tet_count(),
            adj.memory_bytes() as f64 / mesh.tet_count() as f64,
            std::mem::size_of_val(adj.neighbors()) / mesh.tet_count(),
            mesh.memory_bytes() as f64 / mesh.tet_count() as f64,
        );
        group.bench_function(format!("{}_tets", mesh.tet_count()), |b| b.iter(|| FaceAdjacency::build(&mesh).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
