//! Text in pictures: the legend of a 512 x 512 PNG (its labels, title and the bar drawn with them)
//! against encoding that PNG, the goal being at most 2 ms of text a picture.
//! Run: cargo bench --bench text

use criterion::{criterion_group, criterion_main, Criterion};
use tetvr::image::Image;
use tetvr::legend::Legend;
use tetvr::optics::TransferFunction;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("text");
    let tf = TransferFunction::new(&[(0.0, [0.0, 0.0, 1.0]), (350.0, [1.0, 0.0, 0.0])], &[(0.0, 0.0), (350.0, 0.8)], 1.0).unwrap();
    let legend = Legend::new("Equivalent (von-Mises) Stress (psi)", (0.0, 350.0), false);
    let blank = Image::new(512, 512);
    group.bench_function("legend 512x512", |b| {
        b.iter(|| {
            let mut image = blank.clone();
            legend.draw(&mut image, &tf, 1.0, [1.0; 3], None);
            image
        })
    });
    group.bench_function("blank image 512x512 (the clone above)", |b| b.iter(|| blank.clone()));
    group.bench_function("text 'pressure 350.0' at 13 px", |b| {
        let mut image = blank.clone();
        b.iter(|| tetvr::text::draw(&mut image, (10.0, 10.0), "pressure 350.0", 13.0, [0.0; 3], [1.0; 3]))
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.png");
    group.bench_function("encode PNG 512x512", |b| b.iter(|| blank.save(&path, [1.0; 3]).unwrap()));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
