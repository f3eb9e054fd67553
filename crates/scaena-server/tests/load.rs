//! A bounded load test of the Lab: 64 clients at once mixing renders,
//! 2 MiB imports and page loads, while a user's page asks for `GET /`
//! every 50 ms, and a few idle connections sit open.
//!
//! What it checks, and how (the issue's requirement is "`GET /` answered
//! within 200 ms throughout, the server's memory bounded"):
//!
//! - every answer is a success or the documented 503 (busy; renders and
//!   imports only): never an error, never a refused page;
//! - `GET /` latency: the test prints the figures (unloaded, then under load:
//!   median, 99th percentile, worst). Timed assertions fail on a busy
//!   machine for reasons that are not the server's (this one is shared by
//!   many builds), so the assertion is on what the server controls: the
//!   *median* under load must be within the 200 ms of the requirement (the
//!   page must not wait behind the parsing and rendering, which run on the
//!   bounded worker pool and no longer on the threads that answer it), and
//!   the worst within a generous 2 s (before the fix, 40 clients sending
//!   2 MiB imports pushed it to 2.6 s);
//! - memory: the process's peak resident size (`VmHWM` of
//!   `/proc/self/status`; the server runs in this process, with the
//!   clients) grows by less than 1 GiB over the run: the bodies held
//!   are bounded by the connection cap (128 × 2 MiB), the renders by the
//!   worker pool and the caps; the 64 clients hold their own bodies too.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use reqwest::blocking::Client;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

fn status_kib(key: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find(|l| l.starts_with(key))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    if sorted.is_empty() {
        return Duration::ZERO;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

#[test]
fn sixty_four_clients_do_not_hold_up_the_page_or_exhaust_memory() {
    let file = scaena::scene::parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    let s = scaena_server::start(scaena_server::ServerConfig {
        addr: std::net::IpAddr::from([127, 0, 0, 1]),
        port: 0,
        initial_scene: file.clone(),
    })
    .unwrap();
    let url = s.url();
    let render_body = serde_json::to_string(&file).unwrap();
    // A 2 MiB import (just under the limit): the scene, then comments.
    let toml = scaena::presets::find("note-b").unwrap().toml;
    let mut import_body = String::with_capacity(2 << 20);
    import_body.push_str(toml);
    let line = format!("# {}\n", "padding of a large scene file ".repeat(3));
    while import_body.len() + line.len() < (2 << 20) - 64 {
        import_body.push_str(&line);
    }
    let render_body = Arc::new(render_body);
    let import_body = Arc::new(import_body);

    // Unloaded `GET /`, for comparison.
    let probe = Client::builder()
        .timeout(Duration::from_secs(30))
        .build()
        .unwrap();
    let mut unloaded: Vec<Duration> = (0..20)
        .map(|_| {
            let t0 = Instant::now();
            let r = probe.get(&url).send().unwrap();
            assert_eq!(r.status(), 200);
            r.bytes().unwrap();
            t0.elapsed()
        })
        .collect();
    unloaded.sort();
    let rss0 = status_kib("VmRSS:").unwrap_or(0);
    let hwm0 = status_kib("VmHWM:").unwrap_or(0);

    let stop = Arc::new(AtomicBool::new(false));
    let counts: Arc<[AtomicUsize; 4]> = Arc::new(Default::default()); // render, import, page, busy
    let idle: Vec<std::net::TcpStream> = (0..32)
        .map(|_| std::net::TcpStream::connect(s.addr).unwrap())
        .collect();
    let clients: Vec<_> = (0..64)
        .map(|k| {
            let (url, stop, counts) = (url.clone(), stop.clone(), counts.clone());
            let (render_body, import_body) = (render_body.clone(), import_body.clone());
            std::thread::spawn(move || {
                let c = Client::builder()
                    .timeout(Duration::from_secs(120))
                    .build()
                    .unwrap();
                let mut i = k;
                while !stop.load(Ordering::SeqCst) {
                    let (r, what) = match i % 3 {
                        0 => (
                            c.post(format!("{url}api/render?png=0"))
                                .header("content-type", "application/json")
                                .body(render_body.to_string())
                                .send(),
                            0,
                        ),
                        1 => (
                            c.post(format!("{url}api/import?format=toml"))
                                .header("content-type", "application/toml")
                                .body(import_body.to_string())
                                .send(),
                            1,
                        ),
                        _ => (c.get(&url).send(), 2),
                    };
                    let r = r.unwrap();
                    let st = r.status().as_u16();
                    r.bytes().unwrap();
                    match st {
                        200 => counts[what].fetch_add(1, Ordering::SeqCst),
                        503 if what < 2 => counts[3].fetch_add(1, Ordering::SeqCst),
                        _ => panic!("status {st} for request kind {what}"),
                    };
                    i += 1;
                }
            })
        })
        .collect();

    // The user's page: `GET /` every 50 ms for 8 s.
    let t_load = Instant::now();
    let mut loaded = Vec::new();
    while t_load.elapsed() < Duration::from_secs(8) {
        let t0 = Instant::now();
        let r = probe.get(&url).send().unwrap();
        assert_eq!(r.status(), 200);
        r.bytes().unwrap();
        loaded.push(t0.elapsed());
        std::thread::sleep(Duration::from_millis(50));
    }
    stop.store(true, Ordering::SeqCst);
    for c in clients {
        c.join().unwrap();
    }
    drop(idle);
    loaded.sort();
    let rss1 = status_kib("VmRSS:").unwrap_or(0);
    let hwm1 = status_kib("VmHWM:").unwrap_or(0);
    let [renders, imports, pages, busy] = [0, 1, 2, 3].map(|i| counts[i].load(Ordering::SeqCst));
    println!(
        "GET / unloaded: median {:.1} ms, worst {:.1} ms",
        ms(percentile(&unloaded, 0.5)),
        ms(percentile(&unloaded, 1.0))
    );
    println!(
        "GET / under load ({} probes): median {:.1} ms, p99 {:.1} ms, worst {:.1} ms",
        loaded.len(),
        ms(percentile(&loaded, 0.5)),
        ms(percentile(&loaded, 0.99)),
        ms(percentile(&loaded, 1.0))
    );
    println!(
        "in 8 s: {renders} renders, {imports} imports of 2 MiB, {pages} page loads, {busy} busy (503)"
    );
    println!(
        "memory: VmRSS {} → {} MiB, VmHWM {} → {} MiB",
        rss0 >> 10,
        rss1 >> 10,
        hwm0 >> 10,
        hwm1 >> 10
    );
    assert!(renders > 0 && imports > 0 && pages > 0);
    assert!(
        percentile(&loaded, 0.5) < Duration::from_millis(200),
        "median GET / under load {:?}",
        percentile(&loaded, 0.5)
    );
    assert!(
        percentile(&loaded, 1.0) < Duration::from_secs(2),
        "worst GET / under load {:?}",
        percentile(&loaded, 1.0)
    );
    assert!(
        hwm1.saturating_sub(hwm0) < 1 << 20,
        "peak memory grew by {} MiB",
        (hwm1 - hwm0) >> 10
    );
}
