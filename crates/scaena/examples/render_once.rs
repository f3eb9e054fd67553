//! One render of a preset, for instruction counts and profiles
//! (development aid):
//!
//! `cargo run --release -p scaena --example render_once -- note-b 800 400 64 fast 1`
//!
//! Arguments: preset, width, height, sub-sources (or `converged`), `fast`
//! or `naive`, and `1` to run on one thread (any other value: all
//! threads), and how many times to render (the median time is printed).
//! With `SCAENA_COUNT` set, prints the work counted in a second, counting
//! pass.
mod common;

use scaena::illuminance::{Method, render_counted, render_with};

fn main() {
    let args = common::Args::from_env();
    let Some(scene) = args.scene() else {
        return;
    };
    let method = if args.text(4, "fast") == "naive" {
        Method::Naive
    } else {
        Method::Fast
    };
    let parallel = args.text(5, "all") != "1";
    let (dt, r) = common::median(args.num(6, 1), || {
        render_with(&scene, method, parallel, &|_| {})
    });
    let stats = if std::env::var_os("SCAENA_COUNT").is_some() {
        render_counted(&scene, method, parallel).1
    } else {
        Default::default()
    };
    println!("{:?} {:.2} ms {stats:?}", method, dt.as_secs_f64() * 1e3);
    std::hint::black_box(r);
}
