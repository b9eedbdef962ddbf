//! Isosurface extraction on wavelet grids split into 5 tets per cube (98k, 976k, 5M tets), mid-range
//! isovalue: full scan against interval-tree candidates, tree build, and an isovalue whose candidates are
//! 1% of the cells ("high").
//! Run: cargo bench --bench iso

use criterion::{criterion_group, criterion_main, Criterion};
use tetvr::iso::interval_tree::tet_intervals;
use tetvr::iso::{extract, IntervalTree};
use tetvr::mesh::generate::{structured, structured_grid, GridSplit};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("iso");
    group.sample_size(10);
    for n in [27u32, 58, 100] {
        let mesh = structured_grid([n, n, n], GridSplit::Five, structured::wavelet);
        let values = &mesh.field("f").unwrap().values;
        let (lo, hi) = mesh.field("f").unwrap().range();
        let mid = 0.5 * (lo + hi);
        let intervals = tet_intervals(&mesh, values);
        let tree = IntervalTree::build(&intervals);
        let count = |v: f32| {
            let mut c = Vec::new();
            tree.query(v, &mut c);
            c
        };
        // The isovalue above mid-range whose candidates are 1% of the cells (bisection on the count).
        let (mut a, mut b) = (mid, hi);
        for _ in 0..40 {
            let m = 0.5 * (a + b);
            if count(m).len() * 100 > mesh.tet_count() {
                a = m;
            } else {
                b = m;
            }
        }
        let high = a;
        let (mid_c, high_c) = (count(mid), count(high));
        let s = extract(&mesh, values, &[mid], Some(std::slice::from_ref(&mid_c)), None);
        eprintln!(
            "{} tets: mid isovalue {} triangles, {} candidate tets; high isovalue {} candidates ({:.2}%); tree {:.1} bytes/tet",
            mesh.tet_count(),
            s.triangles.len(),
            mid_c.len(),
            high_c.len(),
            100.0 * high_c.len() as f64 / mesh.tet_count() as f64,
            tree.memory_bytes() as f64 / mesh.tet_count() as f64
        );
        let t = mesh.tet_count();
        group.bench_function(format!("{t}_full_scan_mid"), |b| b.iter(|| extract(&mesh, values, &[mid], None, None)));
        group.bench_function(format!("{t}_indexed_mid"), |b| b.iter(|| extract(&mesh, values, &[mid], Some(&[count(mid)]), None)));
        group.bench_function(format!("{t}_full_scan_high"), |b| b.iter(|| extract(&mesh, values, &[high], None, None)));
        group.bench_function(format!("{t}_indexed_high"), |b| b.iter(|| extract(&mesh, values, &[high], Some(&[count(high)]), None)));
        group.bench_function(format!("{t}_tree_build"), |b| b.iter(|| IntervalTree::build(&tet_intervals(&mesh, values))));
        // Candidate retrieval alone: the tree's query against a brute-force filter of the intervals.
        group.bench_function(format!("{t}_tree_query_high"), |b| b.iter(|| count(high)));
        group.bench_function(format!("{t}_brute_force_candidates_high"), |b| {
            b.iter(|| intervals.iter().enumerate().filter(|(_, iv)| iv.0 <= high && high <= iv.1).map(|(i, _)| i as u32).collect::<Vec<u32>>())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
