//! Integration tests of the Lab's HTTP API against a server on 127.0.0.1,
//! port 0.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use base64::Engine as _;
use reqwest::StatusCode;
use reqwest::blocking::Client;
use scaena::scene::SceneFile;
use serde_json::Value;
use std::time::{Duration, Instant};

fn preset(name: &str) -> SceneFile {
    scaena::scene::parse_toml(scaena::presets::find(name).unwrap().toml).unwrap()
}

fn server() -> scaena_server::RunningServer {
    scaena_server::start(scaena_server::ServerConfig {
        addr: std::net::IpAddr::from([127, 0, 0, 1]),
        port: 0,
        initial_scene: preset("note-b"),
    })
    .unwrap()
}

fn client() -> Client {
    Client::builder()
        .timeout(Duration::from_secs(60))
        .no_proxy()
        .build()
        .unwrap()
}

fn post(c: &Client, url: &str, body: impl Into<reqwest::blocking::Body>) -> (StatusCode, Value) {
    let r = c
        .post(url)
        .header("content-type", "application/json")
        .body(body)
        .send()
        .unwrap();
    let status = r.status();
    let text = r.text().unwrap();
    (
        status,
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("not JSON ({e}): {text:.300}")),
    )
}

fn floats(b64: &Value) -> Vec<f32> {
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(b64.as_str().unwrap())
        .unwrap();
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

#[test]
fn page_and_scripts_are_served_embedded() {
    let s = server();
    let c = client();
    let r = c.get(s.url()).send().unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/html")
    );
    assert!(
        r.headers()["content-security-policy"]
            .to_str()
            .unwrap()
            .contains("default-src 'self'")
    );
    let html = r.text().unwrap();
    assert!(html.contains("SCAENA Lab") && html.contains("/lab.js"));
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "the page must not load anything from elsewhere"
    );
    for f in [
        "lab.js",
        "stage.js",
        "wall.js",
        "cards.js",
        "scene.js",
        "palettes.js",
        "lab.css",
    ] {
        let r = c.get(format!("{}{f}", s.url())).send().unwrap();
        assert_eq!(r.status(), 200, "{f}");
        let ct = r.headers()["content-type"].to_str().unwrap().to_string();
        assert!(
            ct.contains(if f.ends_with(".css") {
                "text/css"
            } else {
                "javascript"
            }),
            "{f}: {ct}"
        );
        let body = r.text().unwrap();
        assert!(
            !body.contains("https://"),
            "{f} refers to a remote resource"
        );
    }
    assert_eq!(
        c.get(format!("{}nope.js", s.url()))
            .send()
            .unwrap()
            .status(),
        404
    );
}

#[test]
fn render_note_b_returns_image_floats_and_results() {
    let s = server();
    let c = client();
    let (st, v) = post(
        &c,
        &format!("{}api/render?floats=1", s.url()),
        serde_json::to_string(&preset("note-b")).unwrap(),
    );
    assert_eq!(st, 200, "{v}");
    assert_eq!(v["scene"], "note-b");
    assert_eq!(v["units"], "rel.");
    let surf = &v["surfaces"][0];
    assert_eq!(
        (surf["nx"].as_u64(), surf["ny"].as_u64()),
        (Some(100), Some(50))
    );
    let png = base64::engine::general_purpose::STANDARD
        .decode(surf["png_base64"].as_str().unwrap())
        .unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let rgb = floats(&surf["rgb_f32"]);
    assert_eq!(rgb.len(), 100 * 50 * 3);
    let layers = surf["layers"].as_array().unwrap();
    assert_eq!(layers.len(), 3);
    // The layers add up to the RGB image.
    let parts: Vec<(Vec<f32>, Vec<f32>, Vec<f64>)> = layers
        .iter()
        .map(|l| {
            let col = l["colour_linear_rgb"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            (
                floats(&l["unoccluded_f32"]),
                floats(&l["visibility_f32"]),
                col,
            )
        })
        .collect();
    for i in (0..5000).step_by(37) {
        for ch in 0..3 {
            let sum: f64 = parts
                .iter()
                .map(|(u, vis, c)| f64::from(u[i] * vis[i]) * c[ch])
                .sum();
            assert!(
                (sum - f64::from(rgb[3 * i + ch])).abs() <= 1e-4 * sum.abs().max(1.0),
                "pixel {i} channel {ch}"
            );
        }
    }
    // The key light (x = -1.5) throws the person's shadow right of centre.
    let key = v["results"]["surfaces"][0]["sources"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| {
            v["results"]["sources"][s["source_index"].as_u64().unwrap() as usize]["label"] == "key"
        })
        .unwrap();
    let regions = key["shadow_regions"].as_array().unwrap();
    assert!(
        !regions.is_empty()
            && regions
                .iter()
                .all(|r| r["centroid_xyz_m"][0].as_f64().unwrap() > 0.0),
        "{regions:?}"
    );
    assert_eq!(v["results"]["verdict"]["physical"]["m1"], "refuted");
    assert!(v["results"]["verdict"]["note-v0.1"]["m1"].is_string());
    // Without floats=1 there are no layers; png=0 leaves out the image.
    let (st, v) = post(
        &c,
        &format!("{}api/render?png=0", s.url()),
        serde_json::to_string(&preset("note-a")).unwrap(),
    );
    assert_eq!(st, 200);
    assert!(
        v["surfaces"][0].get("layers").is_none() && v["surfaces"][0].get("png_base64").is_none()
    );
}

#[test]
fn moving_the_key_light_moves_its_shadow() {
    let s = server();
    let c = client();
    let centroid = |x: f64| {
        let mut f = preset("note-b");
        f.sources[0].position_m[0] = x;
        let (st, v) = post(
            &c,
            &format!("{}api/render?png=0", s.url()),
            serde_json::to_string(&f).unwrap(),
        );
        assert_eq!(st, 200, "{v}");
        let key = &v["results"]["surfaces"][0]["sources"][0];
        assert_eq!(key["source_index"], 0);
        assert_eq!(v["results"]["sources"][0]["label"], "key");
        key["shadow_regions"][0]["centroid_xyz_m"][0]
            .as_f64()
            .unwrap()
    };
    assert!(centroid(-1.5) > 0.5);
    assert!(centroid(1.5) < -0.5);
}

#[test]
fn bad_requests_get_400_with_the_library_message_and_location() {
    let s = server();
    let c = client();
    let url = format!("{}api/render", s.url());
    // Syntax error: line and column.
    let (st, v) = post(&c, &url, "{\n  \"schema\": 1,\n  \"source\": [ }");
    assert_eq!(st, 400, "{v}");
    assert_eq!(v["location"]["line"], 3);
    assert!(v["location"]["column"].as_u64().is_some());
    assert!(v["error"].as_str().unwrap().starts_with("line 3, column "));
    // Validation error: field path, the same message as the CLI.
    let mut f = preset("note-b");
    f.sources[1].intensity = Some(-2.0);
    let (st, v) = post(&c, &url, serde_json::to_string(&f).unwrap());
    assert_eq!(st, 400);
    assert_eq!(v["location"]["field"], "source[1].intensity");
    let lib = scaena::scene::resolve_scene(&f, &scaena::scene::NoFiles).unwrap_err();
    assert_eq!(v["error"], lib.to_string());
    // Unknown field, wrong schema, empty body, not UTF-8, unknown query.
    let (st, v) = post(
        &c,
        &url,
        r#"{"schema":1,"source":[{"position_m":[0,1,1],"intensity":1,"watts":3}]}"#,
    );
    assert_eq!(st, 400);
    assert!(v["error"].as_str().unwrap().contains("watts"), "{v}");
    let (st, v) = post(
        &c,
        &url,
        r#"{"schema":2,"source":[{"position_m":[0,1,1],"intensity":1}]}"#,
    );
    assert_eq!(
        (st, v["location"]["field"].as_str()),
        (StatusCode::BAD_REQUEST, Some("schema"))
    );
    let (st, _) = post(&c, &url, "");
    assert_eq!(st, 400);
    let (st, v) = post(&c, &url, vec![0xff, 0xfe, 0x00]);
    assert_eq!(st, 400);
    assert!(v["error"].as_str().unwrap().contains("UTF-8"));
    let (st, _) = post(
        &c,
        &format!("{url}?colour=1"),
        serde_json::to_string(&preset("note-a")).unwrap(),
    );
    assert_eq!(st, 400);
    // A scene that refers to a file: refused, the server reads no files.
    let (st, v) = post(
        &c,
        &url,
        r#"{"schema":1,"source":[{"position_m":[0,3,1],"ies":"/etc/passwd","aim_at_m":[0,0,3]}]}"#,
    );
    assert_eq!(st, 400, "{v}");
    assert!(v["error"].as_str().unwrap().contains("source[0]"), "{v}");
    // Unknown endpoint and preset: 404 as JSON.
    let r = c.get(format!("{}api/nothing", s.url())).send().unwrap();
    assert_eq!(r.status(), 404);
    assert!(r.json::<Value>().unwrap()["error"].is_string());
    let r = c
        .get(format!("{}api/presets/nope", s.url()))
        .send()
        .unwrap();
    assert_eq!(r.status(), 404);
    assert!(
        r.json::<Value>().unwrap()["error"]
            .as_str()
            .unwrap()
            .contains("note-b")
    );
    // Wrong method.
    assert_eq!(c.get(&url).send().unwrap().status(), 405);
}

#[test]
fn oversized_requests_get_413() {
    let s = server();
    let c = client();
    let url = format!("{}api/render", s.url());
    // Body over 2 MiB.
    let mut big = serde_json::to_string(&preset("note-b")).unwrap();
    big.pop();
    big.push_str(&format!(",\"description\":\"{}\"}}", "x".repeat(3 << 20)));
    // The server answers 413 without reading the rest of the body and closes
    // the connection; the client may still be writing and then sees the
    // connection end instead of the answer. Retry a few times, on
    // connections of their own (a closed connection must not stay in the
    // pool of the client the other requests use).
    let mut tries = Vec::new();
    let answer = (0..8).find_map(|_| {
        let r = client()
            .post(&url)
            .header("content-type", "application/json")
            .body(big.clone())
            .send()
            .map_err(|e| tries.push(format!("send: {e:?}")))
            .ok()?;
        let st = r.status();
        let text = r
            .text()
            .map_err(|e| tries.push(format!("read: {e:?}")))
            .ok()?;
        serde_json::from_str::<Value>(&text)
            .map_err(|e| tries.push(format!("{st}: {e}: {text:.200}")))
            .ok()
            .map(|v| (st, v))
    });
    let (st, v) =
        answer.unwrap_or_else(|| panic!("no answer to the oversized body in 8 tries: {tries:#?}"));
    assert_eq!(st, 413, "{v}");
    assert!(v["error"].as_str().unwrap().contains("2 MiB"));
    // Too many pixels for the server (the library would accept them).
    let mut f = preset("note-b");
    f.apply_overrides(Some((2000, 1000)), None);
    assert!(scaena::scene::resolve_scene(&f, &scaena::scene::NoFiles).is_ok());
    let (st, v) = post(&c, &url, serde_json::to_string(&f).unwrap());
    assert_eq!(st, 413, "{v}");
    assert_eq!(v["location"]["field"], "surface[0].resolution");
    // Too many sub-sources.
    let mut f = preset("note-b");
    f.sources[0].subsources = Some(4000);
    let (st, v) = post(&c, &url, serde_json::to_string(&f).unwrap());
    assert_eq!(st, 413, "{v}");
    assert_eq!(v["location"]["field"], "source[0].subsources");
    // Too much work in all.
    let mut f = preset("note-b");
    f.apply_overrides(Some((1000, 1000)), Some(1000));
    let (st, v) = post(&c, &url, serde_json::to_string(&f).unwrap());
    assert_eq!(st, 413, "{v}");
    // The server still answers.
    let (st, _) = post(&c, &url, serde_json::to_string(&preset("note-a")).unwrap());
    assert_eq!(st, 200);
}

#[test]
fn host_header_must_be_loopback() {
    let s = server();
    let c = client();
    let r = c
        .get(format!("{}api/info", s.url()))
        .header("host", "evil.example:8135")
        .send()
        .unwrap();
    assert_eq!(r.status(), 403);
    let r = c
        .get(format!("{}api/info", s.url()))
        .header("host", format!("localhost:{}", s.addr.port()))
        .send()
        .unwrap();
    assert_eq!(r.status(), 200);
}

#[test]
fn presets_initial_import_export() {
    let s = server();
    let c = client();
    let list: Value = c
        .get(format!("{}api/presets", s.url()))
        .send()
        .unwrap()
        .json()
        .unwrap();
    let names: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    let lib: Vec<&str> = scaena::presets::PRESETS.iter().map(|p| p.name).collect();
    assert_eq!(names, lib, "every preset of the library, in order");
    for p in list.as_array().unwrap() {
        assert!(p["summary"].is_string() && p["scene"]["schema"] == 1);
    }
    let one: Value = c
        .get(format!("{}api/presets/note-c", s.url()))
        .send()
        .unwrap()
        .json()
        .unwrap();
    assert_eq!(
        serde_json::from_value::<SceneFile>(one).unwrap(),
        preset("note-c")
    );
    let init: Value = c
        .get(format!("{}api/initial", s.url()))
        .send()
        .unwrap()
        .json()
        .unwrap();
    assert_eq!(
        serde_json::from_value::<SceneFile>(init).unwrap(),
        preset("note-b")
    );
    let info: Value = c
        .get(format!("{}api/info", s.url()))
        .send()
        .unwrap()
        .json()
        .unwrap();
    assert_eq!(info["limits"]["max_pixels"], 1_000_000);

    // Export TOML, import it back: the same scene.
    let f = preset("note-b");
    let r = c
        .post(format!("{}api/export/toml", s.url()))
        .header("content-type", "application/json")
        .body(serde_json::to_string(&f).unwrap())
        .send()
        .unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .contains("toml")
    );
    let toml = r.text().unwrap();
    assert!(toml.contains("[[source]]"));
    assert_eq!(scaena::scene::parse_toml(&toml).unwrap(), f);
    let (st, v) = post(&c, &format!("{}api/import", s.url()), toml);
    assert_eq!(st, 200, "{v}");
    assert_eq!(v["format"], "toml");
    assert_eq!(
        serde_json::from_value::<SceneFile>(v["scene"].clone()).unwrap(),
        f
    );
    let (st, v) = post(
        &c,
        &format!("{}api/import", s.url()),
        serde_json::to_string(&f).unwrap(),
    );
    assert_eq!((st, v["format"].as_str()), (StatusCode::OK, Some("json")));
    // A broken TOML file: line and column.
    let (st, v) = post(
        &c,
        &format!("{}api/import?format=toml", s.url()),
        "schema = 1\n[[source]]\nposition_m = [0, 1\n",
    );
    assert_eq!(st, 400, "{v}");
    assert!(v["location"]["line"].as_u64().is_some());
    // A valid file with an invalid scene.
    let (st, v) = post(&c, &format!("{}api/import", s.url()), "schema = 1\n");
    assert_eq!(st, 400);
    assert_eq!(v["location"]["field"], "source");

    // The wall PNG.
    let r = c
        .post(format!("{}api/png", s.url()))
        .header("content-type", "application/json")
        .body(serde_json::to_string(&f).unwrap())
        .send()
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "image/png");
    assert_eq!(&r.bytes().unwrap()[..4], b"\x89PNG");
    let (st, _) = post(
        &c,
        &format!("{}api/png?surface=5", s.url()),
        serde_json::to_string(&f).unwrap(),
    );
    assert_eq!(st, 400);
}

#[test]
fn concurrent_clients_are_all_served_and_a_heavy_one_does_not_block_the_page() {
    let s = server();
    let url = s.url();
    let deadline = Instant::now() + Duration::from_secs(120);
    // A heavy client: a big render, over and over, for a while.
    let heavy = {
        let url = url.clone();
        std::thread::spawn(move || {
            let c = client();
            let mut f = preset("note-b");
            f.apply_overrides(Some((1000, 500)), Some(64));
            let body = serde_json::to_string(&f).unwrap();
            let mut n = 0;
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(3) && Instant::now() < deadline {
                let r = c
                    .post(format!("{url}api/render?png=0"))
                    .header("content-type", "application/json")
                    .body(body.clone())
                    .send()
                    .unwrap();
                assert!(r.status() == 200 || r.status() == 503, "{}", r.status());
                n += 1;
            }
            n
        })
    };
    // Eight light clients, each sending renders and bad requests.
    let light: Vec<_> = (0..8)
        .map(|k| {
            let url = url.clone();
            std::thread::spawn(move || {
                let c = client();
                let mut f = preset(["note-a", "note-b", "note-c"][k % 3]);
                for i in 0..4 {
                    f.sources[0].position_m[0] = -1.0 + 0.25 * f64::from(i);
                    let (st, v) = post(
                        &c,
                        &format!("{url}api/render?floats=1"),
                        serde_json::to_string(&f).unwrap(),
                    );
                    assert_eq!(st, 200, "client {k}: {v}");
                    assert_eq!(v["scene"], f.name.clone().unwrap());
                    let (st, _) = post(
                        &c,
                        &format!("{url}api/render"),
                        "{\"schema\": 1, \"source\": 3}",
                    );
                    assert_eq!(st, 400);
                }
            })
        })
        .collect();
    // Meanwhile the page and the presets answer quickly.
    let c = client();
    let mut worst = Duration::ZERO;
    for _ in 0..10 {
        let t = Instant::now();
        assert_eq!(c.get(&url).send().unwrap().status(), 200);
        assert_eq!(
            c.get(format!("{url}api/presets")).send().unwrap().status(),
            200
        );
        worst = worst.max(t.elapsed());
        std::thread::sleep(Duration::from_millis(100));
    }
    for t in light {
        t.join().unwrap();
    }
    let n = heavy.join().unwrap();
    println!("heavy renders: {n}; slowest page + presets load while busy: {worst:?}");
    assert!(
        worst < Duration::from_secs(2),
        "the page waited {worst:?} behind renders"
    );
}

#[test]
fn gels_and_colours_come_from_the_library() {
    let s = server();
    let c = client();
    let r = c.get(format!("{}api/gels", s.url())).send().unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .contains("json")
    );
    let gels: Value = r.json().unwrap();
    let gels = gels.as_array().unwrap();
    let lib = scaena::colour::gel::gels();
    assert_eq!(gels.len(), lib.len());
    for (g, l) in gels.iter().zip(lib) {
        assert_eq!(g["name"], l.name);
        assert_eq!(g["description"], l.description);
        let t: Vec<f64> = g["transmission"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        for (x, y) in t.iter().zip(l.transmission) {
            assert!((x - y).abs() < 1e-12, "{}: {t:?}", l.name);
        }
        assert!(
            (g["luminous_transmission"].as_f64().unwrap() - l.luminous_transmission()).abs()
                < 1e-12
        );
    }
    let red = gels.iter().find(|g| g["name"] == "Primary Red").unwrap();
    let t = &red["transmission"];
    assert!(t[0].as_f64() > t[1].as_f64() && t[0].as_f64() > t[2].as_f64());

    let r = c.get(format!("{}api/colours", s.url())).send().unwrap();
    assert_eq!(r.status(), 200);
    let v: Value = r.json().unwrap();
    assert_eq!(v["cct_k_range"], serde_json::json!([1000.0, 40000.0]));
    let named = v["named"].as_array().unwrap();
    for n in [
        "white",
        "warm-white",
        "cool-white",
        "daylight",
        "red",
        "amber",
    ] {
        let e = named
            .iter()
            .find(|e| e["name"] == n)
            .unwrap_or_else(|| panic!("{n} missing"));
        let lib = scaena::colour::named::parse_colour_name(n).unwrap();
        let rgb: Vec<f64> = e["linear_rgb"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        for (x, y) in rgb.iter().zip(lib) {
            assert!((x - y).abs() < 1e-12, "{n}: {rgb:?}");
        }
        let hex = e["display_hex"].as_str().unwrap();
        assert!(hex.len() == 7 && hex.starts_with('#'), "{hex}");
    }
    // Every listed name is accepted by the library in a scene file (in
    // relative units: black has no luminance for photometric ones).
    let mut f = preset("note-a");
    for e in named {
        f.sources[0].colour = Some(scaena::scene::file::ColourSpec::Name(
            e["name"].as_str().unwrap().to_string(),
        ));
        assert!(
            scaena::scene::resolve_scene(&f, &scaena::scene::NoFiles).is_ok(),
            "{}",
            e["name"]
        );
    }
    assert_eq!(
        named.iter().find(|e| e["name"] == "white").unwrap()["display_hex"],
        "#ffffff"
    );
}

#[test]
fn spots_gels_floors_and_units_render_as_physics_says() {
    let s = server();
    let c = client();
    let url = format!("{}api/render?png=0", s.url());
    let render = |f: &SceneFile| {
        let (st, v) = post(&c, &url, serde_json::to_string(f).unwrap());
        assert_eq!(st, 200, "{v}");
        v
    };
    // cross-light: spots given by their flux. A wider beam at the same flux
    // has a lower peak intensity.
    let mut f = preset("cross-light");
    let v0 = render(&f);
    let i0 = v0["results"]["sources"][0]["intensity"].as_f64().unwrap();
    assert_eq!(v0["results"]["sources"][0]["intensity_unit"], "cd");
    f.sources[0].beam_angle_deg = Some(70.0);
    let v1 = render(&f);
    let i1 = v1["results"]["sources"][0]["intensity"].as_f64().unwrap();
    assert!(i1 < i0, "beam 50° → 70°: peak {i0} → {i1}");
    // A Primary Red gel makes the light red.
    f.sources[1].gel = Some(scaena::scene::file::GelSpec::Name("Primary Red".into()));
    let v2 = render(&f);
    let rgb = &v2["results"]["sources"][1]["colour_linear_rgb"];
    let (r, g, b) = (
        rgb[0].as_f64().unwrap(),
        rgb[1].as_f64().unwrap(),
        rgb[2].as_f64().unwrap(),
    );
    assert!(r > 10.0 * g && r > 10.0 * b, "{rgb}");
    assert!(
        v2["results"]["sources"][1]["colour"]
            .as_str()
            .unwrap()
            .contains("Primary Red")
    );
    // Each surface reports illuminance and luminance with units.
    let surf = &v2["results"]["surfaces"][1];
    assert_eq!(surf["surface"], "floor");
    assert_eq!(surf["illuminance_unit"], "lx");
    assert_eq!(surf["luminance_unit"], "cd/m²");
    let (e, l, rho) = (
        surf["illuminance"]["avg"].as_f64().unwrap(),
        surf["luminance"]["avg"].as_f64().unwrap(),
        surf["reflectance"].as_f64().unwrap(),
    );
    assert!((l - rho * e / std::f64::consts::PI).abs() < 1e-6 * e.max(1.0));
    assert!(surf["clipping"]["flagged"].is_boolean());
    // Relative units: flux is refused with its field, intensity works.
    f.settings.units = Some("relative".into());
    let (st, v) = post(&c, &url, serde_json::to_string(&f).unwrap());
    assert_eq!(st, 400);
    assert_eq!(v["location"]["field"], "source[0].flux_lm");
    for src in &mut f.sources {
        src.flux_lm = None;
        src.intensity = Some(5000.0);
    }
    let v3 = render(&f);
    assert_eq!(v3["units"], "rel.");
    assert_eq!(v3["results"]["surfaces"][0]["illuminance_unit"], "rel.");
}

#[test]
fn a_scene_with_an_ies_path_imports_and_renders_once_the_profile_is_inline() {
    let s = server();
    let c = client();
    let toml = include_str!("../../../scenes/ies_wash.toml");
    let (st, v) = post(&c, &format!("{}api/import", s.url()), toml);
    assert_eq!(st, 200, "{v}");
    assert_eq!(v["missing_files"][0]["field"], "source[0].ies");
    assert_eq!(v["missing_files"][0]["path"], "ies/asymmetric_wash.ies");
    let mut f: SceneFile = serde_json::from_value(v["scene"].clone()).unwrap();
    // The server reads no files: rendering refuses the path.
    let url = format!("{}api/render?png=0", s.url());
    let (st, v) = post(&c, &url, serde_json::to_string(&f).unwrap());
    assert_eq!(st, 400);
    assert_eq!(v["location"]["field"], "source[0].ies");
    // With the profile inline (what the page's "Load .ies…" does), it renders.
    f.sources[0].ies = None;
    f.sources[0].ies_data =
        Some(include_str!("../../../scenes/ies/asymmetric_wash.ies").to_string());
    let (st, v) = post(&c, &url, serde_json::to_string(&f).unwrap());
    assert_eq!(st, 200, "{v}");
    let src = &v["results"]["sources"][0];
    assert!(
        src["distribution"]
            .as_str()
            .unwrap()
            .starts_with("IES profile"),
        "{src}"
    );
    assert_eq!(src["intensity_unit"], "cd");
    // A scene without files has no missing_files.
    let (st, v) = post(
        &c,
        &format!("{}api/import", s.url()),
        scaena::presets::find("cross-light").unwrap().toml,
    );
    assert_eq!(st, 200);
    assert!(v.get("missing_files").is_none(), "{v}");
}

#[test]
fn stop_releases_the_port() {
    let s = server();
    let addr = s.addr;
    s.stop();
    assert!(std::net::TcpListener::bind(addr).is_ok());
}

fn server_with(limits: scaena_server::Limits) -> scaena_server::RunningServer {
    scaena_server::start_with(
        scaena_server::ServerConfig {
            addr: std::net::IpAddr::from([127, 0, 0, 1]),
            port: 0,
            initial_scene: preset("note-b"),
        },
        limits,
    )
    .unwrap()
}

/// Send `head` (and `body`) on a connection of its own and read what comes
/// back until the server closes it or `wait` passes: (the text, whether the
/// server closed the connection, how long it took).
fn raw(
    addr: std::net::SocketAddr,
    head: &str,
    body: &[u8],
    wait: Duration,
) -> (String, bool, Duration) {
    use std::io::{Read, Write};
    let t0 = Instant::now();
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.write_all(head.as_bytes()).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    s.set_write_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    // Send the body in pieces, reading what comes meanwhile: the server
    // may answer (and stop reading) before the end.
    for piece in body.chunks(64 << 10) {
        if s.write_all(piece).is_err() {
            break;
        }
        s.set_nonblocking(true).unwrap();
        if let Ok(n) = s.read(&mut buf) {
            got.extend_from_slice(&buf[..n]);
        }
        s.set_nonblocking(false).unwrap();
        if !got.is_empty() {
            break;
        }
    }
    let closed = loop {
        match s.read(&mut buf) {
            Ok(0) => break true,
            Ok(n) => got.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => break true,
            Err(_) if t0.elapsed() > wait => break false,
            Err(_) => {}
        }
    };
    (
        String::from_utf8_lossy(&got).into_owned(),
        closed,
        t0.elapsed(),
    )
}

/// The JSON error body of a raw answer.
fn raw_json(answer: &str) -> Value {
    let body = answer.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    serde_json::from_str(body).unwrap_or_else(|e| panic!("not JSON ({e}): {answer:.400}"))
}

#[test]
fn other_sites_pages_and_forms_cannot_make_the_lab_work() {
    let s = server();
    let c = client();
    let url = format!("{}api/render?png=0", s.url());
    let body = serde_json::to_string(&preset("note-a")).unwrap();
    let own = format!("http://127.0.0.1:{}", s.addr.port());
    let send = |origin: Option<&str>, ct: Option<&str>, url: &str, body: String| {
        let mut r = c.post(url).body(body);
        if let Some(o) = origin {
            r = r.header("origin", o);
        }
        if let Some(t) = ct {
            r = r.header("content-type", t);
        }
        let r = r.send().unwrap();
        let st = r.status();
        let nosniff = r.headers().get("x-content-type-options").cloned();
        let v: Value = serde_json::from_str(&r.text().unwrap()).unwrap_or(Value::Null);
        assert_eq!(
            nosniff.as_ref().map(|h| h.to_str().unwrap()),
            Some("nosniff")
        );
        (st, v)
    };
    // What a page of another site sends: refused, with the JSON error.
    for origin in [
        "http://evil.com",
        "null",
        "http://127.0.0.1:1",
        "https://127.0.0.1",
    ] {
        let (st, v) = send(Some(origin), Some("application/json"), &url, body.clone());
        assert_eq!(st, 403, "{origin}: {v}");
        assert!(v["error"].as_str().unwrap().contains("other sites"), "{v}");
        assert_eq!(v["status"], 403);
    }
    let (st, v) = send(
        Some("http://evil.com"),
        Some("text/plain"),
        &url,
        body.clone(),
    );
    assert_eq!(st, 403, "{v}");
    // What a cross-site form can send (no Origin from old browsers): 415.
    for ct in [
        None,
        Some("text/plain"),
        Some("text/plain;charset=UTF-8"),
        Some("application/x-www-form-urlencoded"),
        Some("multipart/form-data; boundary=x"),
    ] {
        for path in [
            "api/render",
            "api/png",
            "api/figure",
            "api/export/toml",
            "api/import",
        ] {
            let (st, v) = send(None, ct, &format!("{}{path}", s.url()), body.clone());
            assert_eq!(st, 415, "{path} {ct:?}: {v}");
            assert!(v["error"].as_str().unwrap().contains("Content-Type"), "{v}");
        }
    }
    // The Lab's own page (its Origin), and programs (no Origin), are served.
    let (st, v) = send(Some(&own), Some("application/json"), &url, body.clone());
    assert_eq!(st, 200, "{v}");
    let (st, _) = send(None, Some("Application/JSON; charset=utf-8"), &url, body);
    assert_eq!(st, 200);
    // Import takes TOML as application/toml.
    let toml = scaena::presets::find("note-a").unwrap().toml.to_string();
    let (st, v) = send(
        Some(&own),
        Some("application/toml"),
        &format!("{}api/import", s.url()),
        toml,
    );
    assert_eq!(
        (st, v["format"].as_str()),
        (StatusCode::OK, Some("toml")),
        "{v}"
    );
    // Reading is not refused: another site cannot read the answer anyway.
    let r = c
        .get(format!("{}api/info", s.url()))
        .header("origin", "http://evil.com")
        .send()
        .unwrap();
    assert_eq!(r.status(), 200);
    assert!(r.headers().get("access-control-allow-origin").is_none());
}

#[test]
fn a_huge_declared_body_gets_413_at_once_without_100_continue() {
    let s = server();
    let head = format!(
        "POST /api/render HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Type: application/json\r\n\
         Content-Length: 1073741824\r\nExpect: 100-continue\r\n\r\n",
        s.addr.port()
    );
    let (answer, _, took) = raw(s.addr, &head, b"", Duration::from_secs(5));
    assert!(answer.starts_with("HTTP/1.1 413"), "{answer:.300}");
    assert!(!answer.contains("100 Continue"), "{answer:.300}");
    assert!(took < Duration::from_secs(4), "{took:?}");
    let v = raw_json(&answer);
    assert!(v["error"].as_str().unwrap().contains("2 MiB"), "{v}");
    assert_eq!(v["status"], 413);
    // Without a declared length (chunked), 413 once 2 MiB have come.
    let head = format!(
        "POST /api/import HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Type: application/toml\r\n\
         Transfer-Encoding: chunked\r\n\r\n{:x}\r\n",
        s.addr.port(),
        3 << 20
    );
    let body = vec![b'#'; 3 << 20];
    let (answer, _, _) = raw(s.addr, &head, &body, Duration::from_secs(10));
    assert!(answer.starts_with("HTTP/1.1 413"), "{answer:.300}");
    assert_eq!(raw_json(&answer)["status"], 413);
}

/// A client that writes its whole (oversized) body before reading, as
/// simple clients do, still gets the 413: the server closes with a linger
/// instead of resetting the connection under the answer.
#[test]
fn a_client_writing_its_whole_oversized_body_first_still_reads_the_413() {
    use std::io::{Read, Write};
    let s = server();
    for round in 0..5 {
        let body = vec![b'x'; 3 << 20];
        let head = format!(
            "POST /api/render HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Type: application/json\r\n\
             Content-Length: {}\r\n\r\n",
            s.addr.port(),
            body.len()
        );
        let mut c = std::net::TcpStream::connect(s.addr).unwrap();
        c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        c.set_write_timeout(Some(Duration::from_secs(5))).unwrap();
        c.write_all(head.as_bytes()).unwrap();
        // The server may stop reading at any time: a failed write is fine,
        // a lost answer is not.
        for piece in body.chunks(256 << 10) {
            if c.write_all(piece).is_err() {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let mut got = Vec::new();
        let _ = c.read_to_end(&mut got);
        let answer = String::from_utf8_lossy(&got);
        assert!(
            answer.starts_with("HTTP/1.1 413"),
            "round {round}: {answer:.300}"
        );
    }
}

#[test]
fn every_error_is_json_and_every_answer_says_nosniff() {
    let s = server();
    let c = client();
    let check = |r: reqwest::blocking::Response, status: u16| -> Value {
        assert_eq!(r.status(), status, "{}", r.url());
        assert_eq!(
            r.headers()
                .get("x-content-type-options")
                .map(|h| h.to_str().unwrap()),
            Some("nosniff"),
            "{}",
            r.url()
        );
        let url = r.url().to_string();
        let ct = r.headers()["content-type"].to_str().unwrap().to_string();
        let text = r.text().unwrap();
        if status >= 400 {
            assert_eq!(ct, "application/json", "{url}");
            let v: Value = serde_json::from_str(&text).unwrap();
            assert_eq!(v["status"], status);
            assert!(!v["error"].as_str().unwrap().is_empty());
            v
        } else {
            Value::Null
        }
    };
    // Wrong methods: 405 with the methods allowed.
    let r = c.get(format!("{}api/render", s.url())).send().unwrap();
    let allow = r.headers()["allow"].to_str().unwrap().to_string();
    let v = check(r, 405);
    assert!(allow.contains("POST"), "{allow}");
    assert!(v["error"].as_str().unwrap().contains("POST"), "{v}");
    check(
        c.delete(format!("{}api/info", s.url())).send().unwrap(),
        405,
    );
    check(c.put(s.url()).send().unwrap(), 405);
    // Undecodable paths (percent-escapes that are not UTF-8).
    for path in ["%FF", "%C3%28.js", "api/presets/%FF%FE"] {
        let (answer, _, _) = raw(
            s.addr,
            &format!("GET /{path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"),
            b"",
            Duration::from_secs(5),
        );
        assert!(answer.starts_with("HTTP/1.1 4"), "{path}: {answer:.300}");
        assert!(
            answer
                .to_ascii_lowercase()
                .contains("x-content-type-options: nosniff"),
            "{answer:.300}"
        );
        raw_json(&answer);
    }
    // Not found, refused, and successful answers.
    check(c.get(format!("{}nope.js", s.url())).send().unwrap(), 404);
    check(
        c.get(format!("{}nope/deeper", s.url())).send().unwrap(),
        404,
    );
    check(c.get(format!("{}api/nope", s.url())).send().unwrap(), 404);
    check(
        c.get(format!("{}api/info", s.url()))
            .header("host", "evil.example")
            .send()
            .unwrap(),
        403,
    );
    for ok in ["", "lab.js", "api/info", "api/presets/note-a"] {
        check(c.get(format!("{}{ok}", s.url())).send().unwrap(), 200);
    }
    let r = c
        .post(format!("{}api/render?png=0", s.url()))
        .header("content-type", "application/json")
        .body(serde_json::to_string(&preset("note-a")).unwrap())
        .send()
        .unwrap();
    check(r, 200);
}

#[test]
fn the_remote_warning_names_what_it_exposes() {
    let loopback = std::net::SocketAddr::from(([127, 0, 0, 1], 8135));
    assert!(scaena_server::remote_warning(loopback).is_none());
    let w =
        scaena_server::remote_warning(std::net::SocketAddr::from(([0, 0, 0, 0], 8135))).unwrap();
    for word in [
        "0.0.0.0:8135",
        "--allow-remote",
        "render",
        "DNS rebinding",
        "Host",
    ] {
        assert!(w.contains(word), "{word}: {w}");
    }
}

#[test]
fn slow_heads_idle_connections_and_slow_bodies_are_cut_off() {
    let s = server_with(scaena_server::Limits {
        header_timeout_ms: 600,
        idle_timeout_ms: 400,
        body_timeout_ms: 800,
        ..scaena_server::Limits::default()
    });
    // Idle: closed after the idle timeout.
    let (_, closed, took) = raw(s.addr, "", b"", Duration::from_secs(5));
    assert!(
        closed && took < Duration::from_secs(3),
        "idle: {closed} {took:?}"
    );
    // A head sent one byte at a time: cut off at the header timeout.
    let t0 = Instant::now();
    let closed = {
        use std::io::Write;
        let mut c = std::net::TcpStream::connect(s.addr).unwrap();
        let head = format!(
            "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: {}",
            "a".repeat(200)
        );
        !head.bytes().all(|b| {
            std::thread::sleep(Duration::from_millis(25));
            c.write_all(&[b]).is_ok() && t0.elapsed() < Duration::from_secs(6)
        })
    };
    let took = t0.elapsed();
    assert!(
        closed && took < Duration::from_secs(4),
        "head: {closed} {took:?}"
    );
    // A body sent one byte at a time: 408 at the absolute body deadline.
    let head = "POST /api/render HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n";
    let t0 = Instant::now();
    let answer = {
        use std::io::{Read, Write};
        let mut c = std::net::TcpStream::connect(s.addr).unwrap();
        c.write_all(head.as_bytes()).unwrap();
        c.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
        let mut got = Vec::new();
        let mut buf = [0u8; 4096];
        while t0.elapsed() < Duration::from_secs(6) {
            let _ = c.write_all(b" ");
            match c.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => got.extend_from_slice(&buf[..n]),
                Err(_) if !got.is_empty() => break,
                Err(_) => {}
            }
        }
        String::from_utf8_lossy(&got).into_owned()
    };
    let took = t0.elapsed();
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer:.300}");
    assert!(took < Duration::from_secs(4), "body: {took:?}");
    assert_eq!(raw_json(&answer)["status"], 408);
    // The server still answers.
    let r = client().get(s.url()).send().unwrap();
    assert_eq!(r.status(), 200);
}

#[test]
fn idle_connections_cannot_lock_the_page_out() {
    let s = server(); // at most 128 connections
    let idle: Vec<std::net::TcpStream> = (0..400)
        .map(|_| std::net::TcpStream::connect(s.addr).unwrap())
        .collect();
    // The page gets through at once, on a connection of its own.
    let t0 = Instant::now();
    let r = Client::builder()
        .timeout(Duration::from_secs(10))
        .build()
        .unwrap()
        .get(s.url())
        .send()
        .unwrap();
    assert_eq!(r.status(), 200);
    println!("GET / behind 400 idle connections: {:?}", t0.elapsed());
    // The oldest idle connections were closed to make room.
    std::thread::sleep(Duration::from_millis(200));
    let closed = idle
        .iter()
        .filter(|c| {
            use std::io::Read;
            c.set_read_timeout(Some(Duration::from_millis(5))).unwrap();
            let mut b = [0u8; 1];
            match (&**c).read(&mut b) {
                Ok(n) => n == 0,
                Err(e) => !matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ),
            }
        })
        .count();
    assert!(
        closed >= 400 - 128,
        "only {closed} of 400 idle connections closed"
    );
}
