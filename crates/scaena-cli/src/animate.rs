//! `scaena animate`: a scene's keyframes played as frames. Thin: reads the
//! scene, asks [`scaena::view::keyframe::Timeline`] for the still scene at
//! each frame's time, renders the frames in parallel, and writes every
//! frame's surface images and camera views (`[[camera]]`), one animated PNG
//! per surface and per camera ([`scaena::view::animation::apng`], the
//! frames' pixels, one frame every 1/fps s, looping), and one CSV of the
//! measures over time, all or nothing (like `render`).

use crate::io::{self, Outputs};
use anyhow::{Result, anyhow, bail};
use scaena::experiment::Measure;
use scaena::illuminance::{Method, render};
use scaena::scene::{Scene, file_stem};
use scaena::view::keyframe::{Field, Timeline};
use std::path::PathBuf;

/// Most frames one run writes.
pub const MAX_FRAMES: usize = 10_000;

/// What the command line gave.
pub struct Args {
    pub scene: String,
    pub frames: Option<usize>,
    pub fps: Option<f64>,
    pub seconds: Option<f64>,
    pub out: PathBuf,
    pub size: Option<(u64, u64)>,
}

/// The frames' times: `frames` evenly from 0 to `seconds` (both included),
/// or one every 1/`fps` s from 0 to `seconds`.
pub fn frame_times(frames: Option<usize>, fps: Option<f64>, seconds: f64) -> Result<Vec<f64>> {
    if !(seconds.is_finite() && seconds >= 0.0) {
        bail!("--seconds must be a finite number, 0 or more, got {seconds}");
    }
    let times: Vec<f64> = match (frames, fps) {
        (Some(_), Some(_)) => bail!("give --frames or --fps, not both"),
        (Some(0), None) => bail!("--frames must be at least 1"),
        (Some(1), None) => vec![0.0],
        (Some(n), None) => {
            if n > MAX_FRAMES {
                bail!("--frames: at most {MAX_FRAMES}, got {n}");
            }
            (0..n)
                .map(|k| seconds * k as f64 / (n - 1) as f64)
                .collect()
        }
        (None, f) => {
            let fps = f.unwrap_or(10.0);
            if !(fps.is_finite() && fps > 0.0) {
                bail!("--fps must be a number more than 0, got {fps}");
            }
            let n = (seconds * fps + 1e-9).floor() + 1.0;
            if n > MAX_FRAMES as f64 {
                bail!("--fps {fps} over {seconds} s makes {n} frames; at most {MAX_FRAMES}");
            }
            (0..n as usize).map(|k| k as f64 / fps).collect()
        }
    };
    Ok(times)
}

/// The performer the CSV measures: the occluder a source follows, else the
/// first occluder that moves, else the first person.
fn performer(scene: &Scene, tl: &Timeline) -> Option<usize> {
    tl.follows
        .first()
        .map(|f| f.occluder)
        .or_else(|| {
            tl.tracks.iter().find_map(|t| match t.field {
                Field::OccluderPosition(i) => Some(i),
                _ => None,
            })
        })
        .or_else(|| scene.occluders.iter().position(|o| o.kind == "person"))
}

/// Illuminance on a vertical plane facing the audience (normal −z), 0.3 m
/// in front of the performer's position and 1.5 m above it.
fn performer_illuminance(scene: &Scene, file: &scaena::scene::SceneFile, oi: usize) -> f64 {
    use scaena::scene::file::OccluderFile;
    let p = match &file.occluders[oi] {
        OccluderFile::Person { position_m, .. } => *position_m,
        OccluderFile::Cylinder { base_m, .. } => *base_m,
        OccluderFile::Sphere { centre_m, .. } => *centre_m,
        OccluderFile::Box { min_m, max_m, .. } => [(min_m[0] + max_m[0]) / 2.0, min_m[1], min_m[2]],
    };
    let at = glam::DVec3::new(p[0], p[1] + 1.5, p[2] - 0.3);
    let mut probe = scene.clone();
    let Some(first) = scene.surfaces.first() else {
        return 0.0;
    };
    probe.surfaces = vec![scaena::scene::Surface {
        label: "performer".into(),
        centre_m: at,
        normal: glam::DVec3::new(0.0, 0.0, -1.0),
        u: glam::DVec3::new(1.0, 0.0, 0.0),
        v: glam::DVec3::new(0.0, 1.0, 0.0),
        ..first.clone()
    }];
    probe.task_areas.clear();
    probe.cameras.clear();
    scaena::experiment::measure::illuminance_at(&probe, 0, at, None).0
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `scaena animate`.
pub fn run(a: Args) -> Result<()> {
    let (loaded, scene) = io::load_resolved(&a.scene, a.size, None)?;
    let sources: Vec<&str> = scene.sources.iter().map(|s| s.label.as_str()).collect();
    let occluders: Vec<&str> = scene.occluders.iter().map(|o| o.label.as_str()).collect();
    let tl = Timeline::of(&loaded.file, &sources, &occluders)
        .map_err(|e| anyhow!(loaded.spans.locate(e).in_file(&loaded.origin)))?;
    if tl.is_empty() && tl.follows.is_empty() {
        bail!(
            "{}: nothing moves: the scene has no [[keyframe]] (see docs/STAGES.md, keyframes)",
            loaded.origin
        );
    }
    let seconds = a.seconds.unwrap_or_else(|| tl.end_s());
    let times = frame_times(a.frames, a.fps, seconds)?;
    // Every frame's scene is resolved before any work or output.
    let frames = times
        .iter()
        .map(|&t| {
            let file = tl.file_at(&loaded.file, t);
            scaena::scene::resolve_scene(&file, &io::DirLoader(loaded.base.clone()))
                .map(|s| (t, file, s))
                .map_err(|e| anyhow!("{} at t = {t} s: {e}", loaded.origin))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut staging = io::Staging::new(&a.out)?;
    let who = performer(&scene, &tl);
    let shadow_measures: Vec<(String, Measure)> = scene
        .sources
        .iter()
        .filter(|s| s.enabled)
        .map(|s| {
            let m = Measure::parse(&format!("shadow_area:{}", s.label))
                .map_err(|e| anyhow!("{}", e.0))?;
            Ok((format!("shadow_area_m2:{}", s.label), m))
        })
        .collect::<Result<Vec<_>>>()?;
    let verdict = Measure::parse("verdict").map_err(|e| anyhow!("{}", e.0))?;
    let pb = crate::progress::bar(frames.len(), 2);
    pb.set_prefix("animating");
    use rayon::prelude::*;
    let done = frames
        .par_iter()
        .map(|(t, file, s)| -> Result<(Vec<Vec<u8>>, Vec<String>)> {
            let r = render(s, Method::Fast, &|_| {});
            let mut pngs = r
                .surfaces
                .iter()
                .map(|sr| scaena::encode::surface_png(sr, s.settings.exposure))
                .collect::<Result<Vec<_>, String>>()
                .map_err(|e| anyhow!(e))?;
            // Then each camera's view, in camera order.
            for ci in 0..s.cameras.len() {
                let img = scaena::view::render_view(s, ci, &|_| {});
                pngs.push(
                    scaena::view::view_png(&img, s.settings.exposure).map_err(|e| anyhow!(e))?,
                );
            }
            let analysis = scaena::analysis::analyse(s, &r);
            let mut row = vec![scaena::experiment::num(*t)];
            row.push(match who {
                Some(oi) => scaena::experiment::num(performer_illuminance(s, file, oi)),
                None => String::new(),
            });
            // Each source's shadow area, then the verdict.
            for m in shadow_measures.iter().map(|(_, m)| m).chain([&verdict]) {
                row.push(
                    m.read(s, &r, &analysis)
                        .map(|x| x.value.to_string())
                        .unwrap_or_default(),
                );
            }
            pb.inc(1);
            Ok((pngs, row))
        })
        .collect::<Result<Vec<_>>>()?;
    pb.finish_and_clear();
    let stem = file_stem(&scene.name);
    let digits = (frames.len().saturating_sub(1)).to_string().len().max(4);
    let unit = if scene.settings.units == scaena::scene::Units::Photometric {
        "lx"
    } else {
        "rel"
    };
    let mut csv = format!("frame,time_s,E_performer_{unit}");
    for (h, _) in &shadow_measures {
        csv.push(',');
        csv.push_str(&csv_field(h));
    }
    csv.push_str(",verdict\n");
    let mut files = Outputs::default();
    // What each frame's images are: the surfaces, then the cameras.
    let parts: Vec<String> = scene
        .surfaces
        .iter()
        .map(|s| file_stem(&s.label))
        .chain(scene.cameras.iter().map(scaena::view::file_part))
        .collect();
    let dt = if times.len() > 1 {
        times[1] - times[0]
    } else {
        1.0 / a.fps.unwrap_or(10.0)
    };
    let delay = scaena::view::animation::frame_delay(dt);
    for (j, part) in parts.iter().enumerate() {
        let stills: Vec<Vec<u8>> = done.iter().map(|(pngs, _)| pngs[j].clone()).collect();
        let anim = scaena::view::animation::apng(&stills, delay).map_err(|e| anyhow!(e))?;
        files.add(format!("{stem}_{part}_animated.png"), anim);
    }
    for (k, (pngs, row)) in done.into_iter().enumerate() {
        for (part, png) in parts.iter().zip(pngs) {
            files.add(format!("{stem}_{part}_{k:0digits$}.png"), png);
        }
        csv.push_str(&k.to_string());
        for c in row {
            csv.push(',');
            csv.push_str(&csv_field(&c));
        }
        csv.push('\n');
    }
    files.add(format!("{stem}_frames.csv"), csv);
    files.stage(&mut staging)?;
    let written = staging.commit()?;
    eprintln!(
        "{}: {} frames from 0 to {} s; performer: {}",
        scene.name,
        frames.len(),
        scaena::experiment::num(seconds),
        who.map_or("none".to_string(), |i| scene.occluders[i].label.clone())
    );
    eprintln!("wrote {} files to {}", written.len(), a.out.display());
    Ok(())
}
