//! The subcommands.

use crate::io::{self, Outputs};
use crate::progress;
use anyhow::{Context, Result, anyhow};
use scaena::illuminance::{Method, render};
use std::path::Path;

fn file_stem(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The PNG twin of an SVG figure's file name.
fn png_name(svg_name: &str) -> String {
    format!("{}.png", svg_name.strip_suffix(".svg").unwrap_or(svg_name))
}

/// Rasterise SVG figures (name, text) to PNG at 2 pixels per SVG pixel, in
/// parallel.
fn figure_pngs(figures: &[(String, String)]) -> Result<Vec<Vec<u8>>> {
    use rayon::prelude::*;
    figures
        .par_iter()
        .map(|(name, svg)| {
            scaena::figures::raster::svg_to_png(svg, 2.0).map_err(|e| anyhow!("{name}: {e}"))
        })
        .collect()
}

/// `scaena reproduce`.
pub fn reproduce(out: &Path, json: bool) -> Result<()> {
    let repro = scaena::report::reproduce::reproduce().map_err(|e| anyhow!("{e}"))?;
    let mut files = Outputs::default();
    files.add(
        scaena::report::reproduce::RESULTS_FILE,
        repro.results_json.clone(),
    );
    // Each figure as SVG and, for slides, as PNG rasterised from it.
    let pngs = figure_pngs(&repro.figures)?;
    for ((name, svg), png) in repro.figures.iter().zip(pngs) {
        files.add(name.clone(), svg.clone());
        files.add(png_name(name), png);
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
) -> Result<()> {
    let mut loaded = io::load_scene_file(scene_arg)?;
    loaded.file.apply_overrides(size, subsources);
    let scene = io::resolve(&loaded)?;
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
    // Figures for slides: the scene's figure and each surface's image
    // enlarged with whole pixels, as PNG (the raw PNGs keep one pixel per
    // pixel, in the documented pixel order).
    let mut figures = vec![(format!("{stem}.svg"), figure.clone())];
    for (sr, png) in r.surfaces.iter().zip(&pngs) {
        let surface = &scene.surfaces[sr.surface];
        let title = format!("{} — {}", scene.name, surface.label);
        figures.push((
            format!("{}_slide.svg", base_of(surface)),
            scaena::figures::surface_figure(&scene, sr, png, &title),
        ));
    }
    for ((name, _), png) in figures.iter().zip(figure_pngs(&figures)?) {
        files.add(png_name(name), png);
    }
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

/// `scaena check`.
pub fn check(scene_arg: &str) -> Result<()> {
    let loaded = io::load_scene_file(scene_arg)?;
    let scene = io::resolve(&loaded)?;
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
