//! `scaena bench`: how fast the renderer is on this machine, as Markdown
//! tables.
//!
//! Every case is rendered by the naive reference loop (one thread; per
//! pixel, per sub-source, per solid) and by the fast method in the same
//! run, so each figure is also a ratio. Work is counted in a separate,
//! untimed pass (`render_counted`). Timings are medians of repeated runs.
//! See docs/PERFORMANCE.md for what the columns mean.

use anyhow::{Context, Result, anyhow};
use scaena::illuminance::{Method, Render, RenderStats, render_counted, render_with};
use scaena::scene::{NoFiles, Scene, SceneFile, parse_toml, resolve_scene};
use std::fmt::Write;
use std::time::{Duration, Instant};

/// The benchmark stage: 12 sources (6 soft, 6 point) and 6 people.
pub const STAGE12_TOML: &str = include_str!("../../scaena/benches/stage12.toml");

fn scene_file(name: &str) -> Result<SceneFile> {
    let text = if name == "stage12" {
        STAGE12_TOML
    } else {
        scaena::presets::find(name)
            .with_context(|| format!("no preset {name}"))?
            .toml
    };
    parse_toml(text).map_err(|e| anyhow!("{name}: {e}"))
}

/// A scene at a resolution and number of sub-sources.
fn scene(name: &str, w: u64, h: u64, subsources: u64) -> Result<Scene> {
    let mut f = scene_file(name)?;
    f.apply_overrides(Some((w, h)), Some(subsources));
    resolve_scene(&f, &NoFiles).map_err(|e| anyhow!("{name}: {e}"))
}

/// Median wall time of `f`, run at least `min_runs` times and until
/// `budget` is spent (at most `max_runs`).
fn time<T>(
    min_runs: usize,
    max_runs: usize,
    budget: Duration,
    mut f: impl FnMut() -> T,
) -> Duration {
    let start = Instant::now();
    let mut runs = Vec::new();
    while runs.len() < min_runs || (runs.len() < max_runs && start.elapsed() < budget) {
        let t = Instant::now();
        std::hint::black_box(f());
        runs.push(t.elapsed());
    }
    runs.sort();
    runs[runs.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn pixels(scene: &Scene) -> u64 {
    scene.surfaces.iter().map(|s| s.pixel_count() as u64).sum()
}

/// 1234567 → "1.23 M".
fn si(x: f64) -> String {
    if x >= 1e9 {
        format!("{:.2} G", x / 1e9)
    } else if x >= 1e6 {
        format!("{:.2} M", x / 1e6)
    } else {
        format!("{:.1} k", x / 1e3)
    }
}

/// How long to measure.
struct Budget {
    quick: bool,
}

impl Budget {
    fn fast(&self) -> (usize, usize, Duration) {
        if self.quick {
            (3, 15, Duration::from_millis(300))
        } else {
            (7, 60, Duration::from_millis(1500))
        }
    }
    fn naive(&self) -> (usize, usize, Duration) {
        if self.quick {
            (1, 3, Duration::from_millis(500))
        } else {
            (3, 10, Duration::from_secs(4))
        }
    }
}

fn fast_time(b: &Budget, scene: &Scene, parallel: bool) -> Duration {
    let (lo, hi, d) = b.fast();
    time(lo, hi, d, || {
        render_with(scene, Method::Fast, parallel, &|_| {})
    })
}

/// Medians of the naive loop (when `naive`), the fast method on all
/// threads and on one, timed *interleaved*: each round runs the naive loop
/// once, then the fast method `FAST_PER_ROUND` times on all threads and as
/// many on one, so that all three see the same moods of a shared, noisy
/// host and their ratios are measured under the same conditions.
///
/// Each kind of run starts with one untimed run: the first fast render
/// after the naive loop's half second on one core finds the second core
/// asleep, cold caches and its result's memory handed back to the system
/// (≈ 940 page faults for the RGB image alone), which costs it 2–5 ms that
/// a render following a render (the Lab, a sweep) does not pay. The naive
/// loop's own start is a fraction of a per cent of its time.
fn interleaved(b: &Budget, scene: &Scene, naive: bool) -> (Option<Duration>, Duration, Duration) {
    const FAST_PER_ROUND: usize = 5;
    let (lo, hi, budget) = if naive { b.naive() } else { b.fast() };
    let start = Instant::now();
    let (mut tn, mut tf, mut tf1) = (Vec::new(), Vec::new(), Vec::new());
    let mut rounds = 0;
    let run = |method: Method, parallel: bool| {
        let t = Instant::now();
        std::hint::black_box(render_with(scene, method, parallel, &|_| {}));
        t.elapsed()
    };
    while rounds < lo || (rounds < hi && start.elapsed() < budget) {
        if naive {
            tn.push(run(Method::Naive, false));
        }
        // Runs of one kind follow each other (as renders do in the Lab),
        // so that each finds the memory and threads its kind left.
        run(Method::Fast, true);
        for _ in 0..FAST_PER_ROUND {
            tf.push(run(Method::Fast, true));
        }
        run(Method::Fast, false);
        for _ in 0..FAST_PER_ROUND {
            tf1.push(run(Method::Fast, false));
        }
        rounds += 1;
    }
    let median = |mut v: Vec<Duration>| {
        v.sort();
        v.get(v.len() / 2).copied()
    };
    let zero = Duration::ZERO;
    (
        median(tn),
        median(tf).unwrap_or(zero),
        median(tf1).unwrap_or(zero),
    )
}

/// Bit-identity of two renders (every layer value and every RGB value).
fn same(a: &Render, b: &Render) -> bool {
    let bits = |r: &Render| -> Vec<u32> {
        r.surfaces
            .iter()
            .flat_map(|s| {
                s.layers
                    .iter()
                    .flat_map(|l| l.unoccluded.iter().chain(&l.visibility))
                    .chain(&s.rgb)
            })
            .map(|x| x.to_bits())
            .collect()
    };
    bits(a) == bits(b)
}

struct Case {
    label: String,
    scene: Scene,
    naive: bool,
}

fn cases(b: &Budget) -> Result<Vec<Case>> {
    // (preset, columns, rows, sub-sources, whether the naive method runs too)
    let table: [(&str, u64, u64, u64, bool); 6] = [
        ("note-a", 100, 50, 16, true),
        ("note-b", 100, 50, 16, true),
        ("note-c", 100, 50, 16, true),
        ("note-b", 800, 400, 64, true),
        ("note-b", 1600, 800, 256, !b.quick),
        ("stage12", 800, 400, 64, true),
    ];
    table
        .into_iter()
        .map(|(name, w, h, n, naive)| {
            Ok(Case {
                label: format!("{name} {w}x{h}x{n}"),
                scene: scene(name, w, h, n)?,
                naive,
            })
        })
        .collect()
}

fn comparison(out: &mut String, b: &Budget) -> Result<()> {
    let cases = cases(b)?;
    let threads = rayon::current_num_threads();
    let _ = writeln!(
        out,
        "## Naive reference vs fast, same run, timed interleaved (fast on {threads} threads; medians)\n"
    );
    let _ = writeln!(
        out,
        "| case | naive ms | fast ms | speed-up | fast 1-thread ms | speed-up, 1 thread | naive Mpx/s | fast Mpx/s | naive occluder tests | naive tests/s | fast tests/s | naive-equivalent tests/s | identical |"
    );
    let _ = writeln!(
        out,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:-:|"
    );
    let mut work = Vec::new();
    for c in &cases {
        let px = pixels(&c.scene) as f64;
        let (fast_r, fs): (Render, RenderStats) = render_counted(&c.scene, Method::Fast, true);
        work.push((c.label.as_str(), fs));
        let (tn, tf, tf1) = interleaved(b, &c.scene, c.naive);
        let fast_tests =
            (fs.segment_tests + fs.cone_tests + fs.clearance_tests + fs.disc_verdicts) as f64;
        let mpx = |t: Duration| px / t.as_secs_f64() / 1e6;
        if let Some(tn) = tn {
            let (naive_r, ns) = render_counted(&c.scene, Method::Naive, false);
            let n = ns.segment_tests as f64;
            let _ = writeln!(
                out,
                "| {} | {:.1} | {:.2} | **{:.0}x** | {:.2} | {:.0}x | {:.2} | {:.1} | {} | {}/s | {}/s | {}/s | {} |",
                c.label,
                ms(tn),
                ms(tf),
                tn.as_secs_f64() / tf.as_secs_f64(),
                ms(tf1),
                tn.as_secs_f64() / tf1.as_secs_f64(),
                mpx(tn),
                mpx(tf),
                si(n),
                si(n / tn.as_secs_f64()),
                si(fast_tests / tf.as_secs_f64()),
                si(n / tf.as_secs_f64()),
                if same(&naive_r, &fast_r) { "yes" } else { "NO" },
            );
        } else {
            let _ = writeln!(
                out,
                "| {} | — | {:.2} | — | {:.2} | — | — | {:.1} | — | — | {}/s | — | — |",
                c.label,
                ms(tf),
                ms(tf1),
                mpx(tf),
                si(fast_tests / tf.as_secs_f64()),
            );
        }
    }
    let _ = writeln!(
        out,
        "\n## Work of the fast method (counted in a separate pass)\n"
    );
    let _ = writeln!(
        out,
        "| case | pixel × source | undecided (penumbra) | cone verdicts | whole-disc classifications of a tile | of a pixel | their sub-source verdicts | clearance bounds | exact tests |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (label, fs) in work {
        let _ = writeln!(
            out,
            "| {label} | {} | {} | {} | {} | {} | {} | {} | {} |",
            fs.pixel_sources,
            fs.undecided_pixels,
            fs.cone_tests,
            fs.tile_batches,
            fs.disc_batches,
            fs.disc_verdicts,
            fs.clearance_tests,
            fs.segment_tests
        );
    }
    out.push('\n');
    Ok(())
}

fn scaling(out: &mut String, b: &Budget) -> Result<()> {
    let _ = writeln!(
        out,
        "## Cost against pixels (note-b, 64 sub-sources, fast)\n"
    );
    let _ = writeln!(
        out,
        "| size | pixels | fast ms | ns per pixel | fast 1-thread ms | ns per pixel, 1 thread |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|");
    let sizes: &[(u64, u64)] = if b.quick {
        &[(200, 100), (400, 200), (800, 400)]
    } else {
        &[
            (200, 100),
            (400, 200),
            (800, 400),
            (1600, 800),
            (3200, 1600),
        ]
    };
    for &(w, h) in sizes {
        let s = scene("note-b", w, h, 64)?;
        let px = pixels(&s) as f64;
        let t = fast_time(b, &s, true);
        let t1 = fast_time(b, &s, false);
        let _ = writeln!(
            out,
            "| {w}x{h} | {px} | {:.2} | {:.1} | {:.2} | {:.1} |",
            ms(t),
            t.as_secs_f64() * 1e9 / px,
            ms(t1),
            t1.as_secs_f64() * 1e9 / px
        );
    }
    let _ = writeln!(
        out,
        "\n## Cost against sources (stage12 at 400x200, 64 sub-sources, its first k sources, fast)\n"
    );
    let _ = writeln!(
        out,
        "| sources | fast ms | ms per source | fast 1-thread ms |"
    );
    let _ = writeln!(out, "|---:|---:|---:|---:|");
    let full = scene("stage12", 400, 200, 64)?;
    for k in [1usize, 2, 3, 6, 12] {
        let mut s = full.clone();
        for (i, src) in s.sources.iter_mut().enumerate() {
            src.enabled = i < k;
        }
        let t = fast_time(b, &s, true);
        let t1 = fast_time(b, &s, false);
        let _ = writeln!(
            out,
            "| {k} | {:.2} | {:.2} | {:.2} |",
            ms(t),
            ms(t) / k as f64,
            ms(t1)
        );
    }
    let _ = writeln!(
        out,
        "\n## Cost against sub-sources (note-b at 800x400, fast)\n"
    );
    let _ = writeln!(
        out,
        "| sub-sources | fast ms | whole-disc classifications (tiles + pixels) | clearance bounds | exact tests |"
    );
    let _ = writeln!(out, "|---:|---:|---:|---:|---:|");
    for n in [16u64, 64, 256] {
        let s = scene("note-b", 800, 400, n)?;
        let (_, st) = render_counted(&s, Method::Fast, true);
        let t = fast_time(b, &s, true);
        let _ = writeln!(
            out,
            "| {n} | {:.2} | {} | {} | {} |",
            ms(t),
            si((st.tile_batches + st.disc_batches) as f64),
            si(st.clearance_tests as f64),
            si(st.segment_tests as f64)
        );
    }
    out.push('\n');
    Ok(())
}

/// Where the time of `scaena render note-b --size 800x400 --subsources 64`
/// goes, step by step: the same library calls as the command, without the
/// file writes.
fn phases(out: &mut String, b: &Budget) -> Result<()> {
    let (lo, hi, d) = b.fast();
    let file = {
        let mut f = scene_file("note-b")?;
        f.apply_overrides(Some((800, 400)), Some(64));
        f
    };
    let t_resolve = time(lo, hi, d, || resolve_scene(&file, &NoFiles));
    let scene = resolve_scene(&file, &NoFiles).map_err(|e| anyhow!("{e}"))?;
    let mut bare = scene.clone();
    bare.occluders.clear();
    let t_shading = time(lo, hi, d, || {
        render_with(&bare, Method::Fast, true, &|_| {})
    });
    let t_render = time(lo, hi, d, || {
        render_with(&scene, Method::Fast, true, &|_| {})
    });
    let r = render_with(&scene, Method::Fast, true, &|_| {});
    let t_analysis = time(lo, hi, d, || scaena::analysis::analyse(&scene, &r));
    let analysis = scaena::analysis::analyse(&scene, &r);
    let t_json = time(lo, hi, d, || {
        let res = scaena::report::results::results(&scene, analysis.clone());
        serde_json::to_string_pretty(&res).unwrap_or_default()
    });
    let results = scaena::report::results::results(&scene, analysis.clone());
    let sr = r.surfaces.first().context("no surface")?;
    let surface = scene.surfaces.first().context("no surface")?;
    let t_png = time(lo, hi, d, || {
        scaena::encode::surface_png(sr, scene.settings.exposure)
    });
    // Streamed, as `scaena render` writes them (here into a sink: the
    // encoding without the file system).
    let t_npy = time(lo, hi, d, || {
        scaena::encode::write_surface_npy(sr, &mut std::io::sink())
    });
    let t_csv = time(lo, hi, d, || {
        scaena::encode::write_surface_csv(surface, sr, &mut std::io::sink())
    });
    // As `scaena render` does: the figure embeds the PNGs already encoded.
    let pngs: Vec<Vec<u8>> = r
        .surfaces
        .iter()
        .map(|sr| scaena::encode::surface_png(sr, scene.settings.exposure))
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow!(e))?;
    let t_svg = time(lo, hi, d, || {
        scaena::figures::scene_figure_with_pngs(&scene, &r, &results.analysis, &scene.name, &pngs)
    });
    let rows = [
        ("parse + resolve the scene", t_resolve),
        ("shading (render without occluders)", t_shading),
        (
            "visibility (render − shading)",
            t_render.saturating_sub(t_shading),
        ),
        ("analysis", t_analysis),
        ("results JSON", t_json),
        ("PNG encoding", t_png),
        (".npy encoding (streamed)", t_npy),
        ("CSV encoding (streamed)", t_csv),
        ("SVG figure (embeds the PNG above)", t_svg),
    ];
    let total: Duration = rows.iter().map(|r| r.1).sum();
    let _ = writeln!(
        out,
        "## Where the time goes: note-b 800x400x64, in-process, no file writes\n"
    );
    let _ = writeln!(out, "| step | ms | share |");
    let _ = writeln!(out, "|---|---:|---:|");
    for (name, t) in rows {
        let _ = writeln!(
            out,
            "| {name} | {:.2} | {:.0} % |",
            ms(t),
            100.0 * t.as_secs_f64() / total.as_secs_f64()
        );
    }
    let _ = writeln!(out, "| total | {:.2} | |", ms(total));
    out.push('\n');
    Ok(())
}

/// Run every benchmark and return the tables (Markdown). `quick` uses
/// shorter timings and skips the naive loop at 1600 x 800 x 256 and the
/// two largest sizes (a few seconds, not a few minutes).
///
/// # Errors
/// Only if a built-in scene failed to load.
pub fn run(quick: bool) -> Result<String> {
    let b = Budget { quick };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# scaena bench{} — SCAENA {}, {} threads\n",
        if quick { " --quick" } else { "" },
        scaena::VERSION,
        rayon::current_num_threads()
    );
    comparison(&mut out, &b)?;
    scaling(&mut out, &b)?;
    phases(&mut out, &b)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_bench_scenes_load() {
        for name in ["note-a", "note-b", "note-c", "stage12"] {
            let s = super::scene(name, 40, 20, 8);
            assert!(s.is_ok(), "{name}: {:?}", s.err());
        }
        let s = super::scene("stage12", 40, 20, 8).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.sources.len(), 12);
        assert_eq!(s.occluders.len(), 6);
        let soft = s
            .sources
            .iter()
            .filter(|x| !matches!(x.emitter, scaena::scene::Emitter::Point))
            .count();
        assert_eq!(soft, 6);
    }
}
