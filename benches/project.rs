//! Cell projection of the VTK-wavelet grids VTK's projected-tetrahedra figures use (27^3 and 58^3 cubes
//! x 5 tets: 98,415 and 975,560 tets) at 512 x 512, pre-integrated 128 x 128 x 64, early termination
//! 0.99, MPVO and centroid order; and the MPVO sort alone. Run: cargo bench --bench project
//! (RMSE against the reference comes from `tetvr compare`.)

use criterion::{criterion_group, criterion_main, Criterion};
use tetvr::camera::{Camera, Projection};
use tetvr::mesh::generate::{structured, structured_grid, GridSplit};
use tetvr::mesh::FaceAdjacency;
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::{Integrator, PreintegrationTable, TransferFunction};
use tetvr::project::screen::ScreenTransform;
use tetvr::project::{OrderStats, ProjectSettings, Projector, VisibilityGraph, VisibilitySort};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("project");
    group.sample_size(10);
    for cells in [27, 58] {
        let mesh = structured_grid([cells; 3], GridSplit::Five, structured::wavelet);
        let (lo, hi) = mesh.field("f").unwrap().range();
        let bounds = mesh.bounds();
        let tf = TransferFunction::preset("viridis", (lo as f64, hi as f64), 0.6, (bounds.1 - bounds.0).length() / 20.0).unwrap();
        let table = PreintegrationTable::build(&tf, (lo as f64, hi as f64), mesh.longest_edge(), TableSize::default()).unwrap();
        let camera = Camera::framing(bounds, 30.0, 20.0, Projection::Perspective { fov_y_deg: 30.0 }, 512, 512);
        for (name, sort) in [("mpvo", VisibilitySort::Mpvo), ("centroid", VisibilitySort::Centroid)] {
            let projector = Projector::new(&mesh, "f", sort).unwrap();
            group.bench_function(format!("{}_tets_512x512_{name}", mesh.tet_count()), |b| {
                b.iter(|| projector.render(&camera, Integrator::Table(&table), ProjectSettings::default(), &|_| {}))
            });
        }
        let adjacency = FaceAdjacency::build(&mesh).unwrap();
        let convex = tetvr::mesh::convexity::is_convex(&mesh, &adjacency);
        let view = ScreenTransform::new(&camera, mesh.origin());
        let screen: Vec<_> = mesh.positions().iter().map(|p| view.vertex(glam::Vec3::from_array(*p).as_dvec3())).collect();
        group.bench_function(format!("{}_tets_mpvo_sort_only", mesh.tet_count()), |b| {
            b.iter(|| VisibilityGraph::build(&mesh, &adjacency, convex, &view, &screen).order(&mesh, &adjacency, &view, &mut OrderStats::default()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
