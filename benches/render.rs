//! Offscreen frames at 1280×720 with 1,000, 5,000 and 16,000 drones (random display-plane
//! layout, bloom on), on whatever adapter the renderer picks (lavapipe on machines without a
//! GPU). `draw` renders and waits for the GPU; `render` also reads the image back, as
//! screenshots and videos do.
//!
//! `cargo bench --bench render` (needs Mesa's software drivers or a GPU).

// criterion's macros generate undocumented functions.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::time::Duration;
use swarmcade::render::{Camera, OffscreenRenderer, RenderOptions, Scene, demo};

fn frames(c: &mut Criterion) {
    let mut renderer = match OffscreenRenderer::new(1280, 720, RenderOptions::default()) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    eprintln!("adapter: {}", renderer.adapter());
    let mut group = c.benchmark_group("render_1280x720_bloom");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for n in [1_000usize, 5_000, 16_000] {
        let (drones, (lo, hi)) = demo::random_display(n, 42);
        let camera = Camera::audience(lo, hi);
        let scene = Scene::new(&drones, camera);
        renderer.draw(&scene).expect("warm-up frame");
        group.bench_with_input(BenchmarkId::new("draw", n), &scene, |b, scene| {
            b.iter(|| renderer.draw(scene).expect("frame"))
        });
        group.bench_with_input(BenchmarkId::new("render", n), &scene, |b, scene| {
            b.iter(|| renderer.render(scene).expect("frame"))
        });
    }
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
