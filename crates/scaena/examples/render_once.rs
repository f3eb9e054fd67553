//! One render of a preset, for instruction counts and profiles
//! (development aid):
//!
//! `cargo run --release -p scaena --example render_once -- note-b 800 400 64 fast 1`
//!
//! Arguments: preset, width, height, sub-sources, `fast` or `naive`, and
//! `1` to run on one thread (any other value: all threads), and how many
//! times to render (the median time is printed). With `SCAENA_COUNT` set,
//! prints the work counted in a second, counting pass.
use scaena::illuminance::{Method, render_counted, render_with};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or_else(|| d.to_string());
    let num = |i: usize, d: u64| arg(i, "").parse::<u64>().unwrap_or(d);
    let Some(p) = scaena::presets::find(&arg(0, "note-b")) else {
        eprintln!("unknown preset; try {}", scaena::presets::names());
        return;
    };
    let Ok(mut file) = scaena::scene::parse_toml(p.toml) else {
        return;
    };
    file.apply_overrides(Some((num(1, 800), num(2, 400))), Some(num(3, 64)));
    let Ok(scene) = scaena::scene::resolve_scene(&file, &scaena::scene::NoFiles) else {
        return;
    };
    let method = if arg(4, "fast") == "naive" {
        Method::Naive
    } else {
        Method::Fast
    };
    let parallel = arg(5, "all") != "1";
    let repeat = num(6, 1).max(1);
    let mut times = Vec::new();
    let mut r = None;
    for _ in 0..repeat {
        let t = std::time::Instant::now();
        r = Some(render_with(&scene, method, parallel, &|_| {}));
        times.push(t.elapsed());
    }
    times.sort();
    let dt = times[times.len() / 2];
    let stats = if std::env::var_os("SCAENA_COUNT").is_some() {
        render_counted(&scene, method, parallel).1
    } else {
        Default::default()
    };
    println!("{:?} {:.2} ms {stats:?}", method, dt.as_secs_f64() * 1e3);
    std::hint::black_box(r);
}
