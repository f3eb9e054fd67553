//! The subcommands.

use crate::io::{self, Outputs};
use crate::progress;
use anyhow::{Context, Result, anyhow};
use scaena::illuminance::{Method, render};
use scaena::scene::file_stem;
use std::path::Path;

/// `scaena reproduce`.
pub fn reproduce(out: &Path, json: bool) -> Result<()> {
    let repro = scaena::report::reproduce::reproduce().map_err(|e| anyhow!("{e}"))?;
    let mut files = Outputs::default();
    files.add(
        scaena::report::reproduce::RESULTS_FILE,
        repro.results_json.clone(),
    );
    for (name, svg) in &repro.figures {
        files.add(name.clone(), svg.clone());
    }
    files.add("report.md", repro.report_md);
    files.add("report.html", repro.report_html);
    let written = files.commit(out)?;
    if json {
        println!("{}", repro.results_json);
    }
    for line in &repro.summary {
        eprintln!("{line}");
    }
    eprintln!("wrote {} files to {}", written.len(), out.display());
    Ok(())
}

/// `scaena render`.
pub fn render_cmd(
    scene_arg: &str,
    out: &Path,
    size: Option<(u64, u64)>,
    subsources: Option<u64>,
    json: bool,
    deny_warnings: bool,
) -> Result<()> {
    let mut loaded = io::load_scene_file(scene_arg)?;
    loaded.file.apply_overrides(size, subsources);
    let scene = io::resolve(&loaded)?;
    print_warnings(&loaded, &scene, deny_warnings)?;
    let rows = scaena::illuminance::work_rows(&scene);
    let pb = progress::bar(rows, 2000);
    let r = render(&scene, Method::Fast, &|n| pb.inc(n as u64));
    pb.finish_and_clear();
    let stem = file_stem(&scene.name);
    let base_of =
        |surface: &scaena::scene::Surface| format!("{stem}_{}", file_stem(&surface.label));
    // Two branches in parallel. One analyses, encodes the display PNGs
    // (the analysis leaves a core free part of the time), then writes the
    // results and the figure, which embeds the same PNG bytes. The other
    // streams the float data (.npy) and the CSV, which need only the
    // render, under temporary names.
    let mut staging = io::Staging::new(out)?;
    let (made, staged) = rayon::join(
        || -> Result<_> {
            let (analysis, pngs) = rayon::join(
                || scaena::analysis::analyse(&scene, &r),
                || {
                    use rayon::prelude::*;
                    r.surfaces
                        .par_iter()
                        .map(|sr| scaena::encode::surface_png(sr, scene.settings.exposure))
                        .collect::<Result<Vec<_>, String>>()
                },
            );
            let pngs = pngs.map_err(|e| anyhow!(e))?;
            let results = scaena::report::results::results(&scene, analysis);
            let texts = rayon::join(
                || serde_json::to_string_pretty(&results),
                || {
                    scaena::figures::scene_figure_with_pngs(
                        &scene,
                        &r,
                        &results.analysis,
                        &scene.name,
                        &pngs,
                    )
                },
            );
            Ok((results, pngs, texts))
        },
        || -> Result<()> {
            for sr in &r.surfaces {
                let surface = &scene.surfaces[sr.surface];
                let base = base_of(surface);
                // Straight from the render into the file.
                staging.write_with(&format!("{base}.npy"), |w| {
                    scaena::encode::write_surface_npy(sr, w)
                })?;
                // Large (50 bytes a pixel): streamed, never held whole.
                staging.write_with(&format!("{base}.csv"), |w| {
                    scaena::encode::write_surface_csv(surface, sr, w)
                })?;
            }
            Ok(())
        },
    );
    staged?;
    let (results, pngs, (results_json, figure)) = made?;
    let results_json = results_json.context("results JSON")?;
    let mut files = Outputs::default();
    for (sr, png) in r.surfaces.iter().zip(pngs) {
        files.add(format!("{}.png", base_of(&scene.surfaces[sr.surface])), png);
    }
    files.add(format!("{stem}_results.json"), results_json.clone());
    files.add(format!("{stem}.svg"), figure);
    files.stage(&mut staging)?;
    let written = staging.commit()?;
    if json {
        println!("{results_json}");
    }
    let v = &results.analysis.verdict;
    eprintln!(
        "M1 (one ideal point source): physical: {} {:?}; note-v0.1: {} {:?}",
        v.physical.m1, v.physical.paths, v.note_v0_1.m1, v.note_v0_1.paths
    );
    eprintln!("wrote {} files to {}", written.len(), out.display());
    Ok(())
}

/// Print the scene's warnings to stderr; with `deny`, any is an error.
fn print_warnings(loaded: &io::Loaded, scene: &scaena::scene::Scene, deny: bool) -> Result<()> {
    let warnings = scaena::scene::warnings(scene);
    for w in &warnings {
        eprintln!("warning: {}", w.in_file(&loaded.origin, &loaded.spans));
    }
    if deny && !warnings.is_empty() {
        anyhow::bail!(
            "{}: {} warning(s), and --deny-warnings makes them errors",
            loaded.origin,
            warnings.len()
        );
    }
    Ok(())
}

/// `scaena check`.
pub fn check(scene_arg: &str, deny_warnings: bool) -> Result<()> {
    let loaded = io::load_scene_file(scene_arg)?;
    let scene = io::resolve(&loaded)?;
    print_warnings(&loaded, &scene, deny_warnings)?;
    let px: usize = scene.surfaces.iter().map(|s| s.pixel_count()).sum();
    println!(
        "{}: OK — scene \"{}\": {} surface(s), {} pixels, {} occluder(s), {} source(s)",
        loaded.origin,
        scene.name,
        scene.surfaces.len(),
        px,
        scene.occluders.len(),
        scene.sources.len()
    );
    Ok(())
}

/// `scaena gels`.
pub fn gels() -> Result<()> {
    for g in scaena::colour::gel::all_gels() {
        let t = g.transmission;
        println!(
            "{:<20} [{:.3}, {:.3}, {:.3}]  {}",
            g.name, t[0], t[1], t[2], g.description
        );
    }
    Ok(())
}

/// `scaena serve`.
pub fn serve(mut loaded: io::Loaded, addr: std::net::IpAddr, port: u16) -> Result<()> {
    // Validate first so that a bad scene is reported here, not in the page.
    io::resolve(&loaded)?;
    // The page's scenes are self-contained: put IES files inline.
    let dir = io::DirLoader(loaded.base.clone());
    for (i, s) in loaded.file.sources.iter_mut().enumerate() {
        if let Some(path) = s.ies.take() {
            use scaena::scene::FileLoader;
            let text = dir
                .load(&path)
                .map_err(|e| anyhow!("{}: source[{i}].ies: {e}", loaded.origin))?;
            s.ies_data = Some(text);
        }
    }
    scaena_server::run_blocking(scaena_server::ServerConfig {
        addr,
        port,
        initial_scene: loaded.file,
    })
    .map_err(|e| anyhow!(e))
}
