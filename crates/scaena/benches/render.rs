//! Criterion benchmarks of the renderer: the naive reference loop (one
//! thread; per pixel, per sub-source, per solid) against the fast method,
//! on the note's scenarios and on a busier stage, in the same run.
//!
//! `cargo bench -p scaena --features bench` (all of it takes a few
//! minutes: the naive loop at 1600 x 800 x 256 alone needs about ten
//! seconds per run). For a quick table with ratios, work counts and the
//! time split, see `scaena bench`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use scaena::illuminance::{Method, render_with};
use scaena::scene::{NoFiles, Scene, parse_toml, resolve_scene};
use std::time::Duration;

const STAGE12: &str = include_str!("stage12.toml");

fn scene(name: &str, w: u64, h: u64, subsources: u64) -> Scene {
    let text = if name == "stage12" {
        STAGE12
    } else {
        match scaena::presets::find(name) {
            Some(p) => p.toml,
            None => panic!("no preset {name}"),
        }
    };
    let mut f = parse_toml(text).unwrap_or_else(|e| panic!("{name}: {e}"));
    f.apply_overrides(Some((w, h)), Some(subsources));
    resolve_scene(&f, &NoFiles).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn cases() -> Vec<(String, Scene)> {
    let mut v = Vec::new();
    for name in ["note-a", "note-b", "note-c"] {
        v.push((format!("{name}_100x50x16"), scene(name, 100, 50, 16)));
    }
    v.push(("note-b_800x400x64".into(), scene("note-b", 800, 400, 64)));
    v.push((
        "note-b_1600x800x256".into(),
        scene("note-b", 1600, 800, 256),
    ));
    v.push(("stage12_800x400x64".into(), scene("stage12", 800, 400, 64)));
    v
}

fn render(c: &mut Criterion) {
    let mut group = c.benchmark_group("render");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    for (label, s) in cases() {
        let pixels: usize = s.surfaces.iter().map(|x| x.pixel_count()).sum();
        group.throughput(Throughput::Elements(pixels as u64));
        group.bench_function(BenchmarkId::new("fast", &label), |b| {
            b.iter(|| render_with(&s, Method::Fast, true, &|_| {}));
        });
        group.bench_function(BenchmarkId::new("fast_1_thread", &label), |b| {
            b.iter(|| render_with(&s, Method::Fast, false, &|_| {}));
        });
        group.bench_function(BenchmarkId::new("naive", &label), |b| {
            b.iter(|| render_with(&s, Method::Naive, false, &|_| {}));
        });
    }
    group.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
