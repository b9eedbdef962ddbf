//! Ray casting a generated 975,560-tet grid (58^3 cubes x 5, wavelet field) at 512 x 512, pre-integrated
//! 128 x 128 x 64, early termination 0.99, in the file's order and renumbered along a Morton curve
//! (`mesh::order`, what a scene renders). Run: cargo bench --bench raycast
//! (RMSE against the reference and the 1024 x 1024 figure come from `tetvr render --stats` / `tetvr diff`.)

use criterion::{criterion_group, criterion_main, Criterion};
use tetvr::camera::{Camera, Projection};
use tetvr::mesh::generate::{structured, structured_grid, GridSplit};
use tetvr::mesh::order::MeshOrder;
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::{PreintegrationTable, TransferFunction};
use tetvr::raycast::{Integrator, RaycastSettings, Raycaster};

fn bench(c: &mut Criterion) {
    let mesh = structured_grid([58, 58, 58], GridSplit::Five, structured::wavelet);
    let (lo, hi) = mesh.field("f").unwrap().range();
    let bounds = mesh.bounds();
    let tf = TransferFunction::preset("viridis", (lo as f64, hi as f64), 0.6, (bounds.1 - bounds.0).length() / 20.0).unwrap();
    let table = PreintegrationTable::build(&tf, (lo as f64, hi as f64), 2.0 / 58.0 * 3f64.sqrt(), TableSize::default()).unwrap();
    let camera = Camera::framing(bounds, 30.0, 20.0, Projection::Perspective { fov_y_deg: 30.0 }, 512, 512);
    let morton = MeshOrder::morton(&mesh).renumber(&mesh);
    let mut group = c.benchmark_group("raycast");
    group.sample_size(10);
    for (order, mesh) in [("file_order", &mesh), ("morton_order", &morton)] {
        let caster = Raycaster::new(mesh, "f").unwrap();
        group.bench_function(format!("{}_tets_512x512_table_{order}", mesh.tet_count()), |b| {
            b.iter(|| caster.render(&camera, Integrator::Table(&table), RaycastSettings::default(), &|_| {}))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
