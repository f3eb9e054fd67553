//! The subcommands.

use crate::io::{self, Outputs};
use crate::progress;
use anyhow::{Context, Result, anyhow, bail};
use scaena::illuminance::{Method, render};
use scaena::scene::file_stem;
use std::path::Path;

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
    eprintln!("{}", wrote(out, &written));
    Ok(())
}

/// An output format of `scaena render`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The display image of every surface (tonemapped, sRGB).
    Png,
    /// Linear irradiance of every surface, float32, H × W × 3.
    Npy,
    /// One line per pixel of every surface (large: 50 bytes a pixel).
    Csv,
    /// The results: statistics, shadows, mixing, verdicts.
    Json,
    /// A figure of the scene with every surface's image (SVG), and for
    /// slides the same figure and each surface enlarged as PNG.
    Svg,
}

/// What the figure's images show (`scaena render`'s figure options): the
/// Lab's view modes, drawn by the library's figure code
/// ([`scaena::figures::FigureView`]). Left out: the tonemapped figure.
#[derive(Debug, Clone, clap::Args)]
#[command(next_help_heading = "Figure")]
pub struct FigureArgs {
    /// What the figure's surface images show: tonemapped (the display
    /// image with shadow edges), false-colour (illuminance in viridis
    /// with isolux lines and a colour bar) or visibility (one light's v,
    /// lines at the umbra, shadow and penumbra thresholds; needs
    /// --figure-source).
    #[arg(long, value_name = "VIEW", default_value = "tonemapped")]
    pub figure_view: String,
    /// One light alone in the figure: its label or index (its own light,
    /// tonemapped or in false colour, or its visibility).
    #[arg(long, value_name = "SOURCE")]
    pub figure_source: Option<String>,
    /// Top of the false-colour scale: max, a percentile (p99, p95: a hot
    /// spot is left out so the shadows get colours) or a value in lx (rel.
    /// in relative scenes); rounded up to a round number.
    #[arg(long, value_name = "RANGE", default_value = "max")]
    pub figure_range: String,
    /// Isolux lines: auto (round levels in false colour, none on the
    /// tonemapped image), off, or levels separated by commas (50,100,200;
    /// drawn on the tonemapped image too), at most 32.
    #[arg(long, value_name = "LEVELS", default_value = "auto")]
    pub isolux: String,
}

impl FigureArgs {
    /// The words, checked before any work (the source once the scene is
    /// read: see [`Self::view`]).
    fn parsed(&self) -> Result<scaena::figures::FigureView> {
        use scaena::figures::{FigureMode, FigureView, Isolux, ScaleRange};
        Ok(FigureView {
            mode: FigureMode::parse(&self.figure_view)
                .map_err(|e| anyhow!("--figure-view: {e}"))?,
            source: None,
            range: ScaleRange::parse(&self.figure_range)
                .map_err(|e| anyhow!("--figure-range: {e}"))?,
            isolux: Isolux::parse(&self.isolux).map_err(|e| anyhow!("--isolux: {e}"))?,
        })
    }

    /// The view for `scene`.
    fn view(&self, scene: &scaena::scene::Scene) -> Result<scaena::figures::FigureView> {
        use scaena::figures::FigureView;
        let mut view = self.parsed()?;
        if let Some(name) = &self.figure_source {
            view.source = Some(
                FigureView::source_named(scene, name)
                    .map_err(|e| anyhow!("--figure-source: {e}"))?,
            );
        }
        view.check(scene).map_err(|e| anyhow!("figure view: {e}"))?;
        Ok(view)
    }
}

/// What `render` writes unless told otherwise (no CSV: 382 MB at
/// 4000 × 2000).
pub const DEFAULT_FORMATS: &str = "png,npy,json,svg";

/// `scaena render`.
#[allow(clippy::too_many_arguments)]
pub fn render_cmd(
    scene_arg: &str,
    out: &Path,
    size: Option<(u64, u64)>,
    subsources: Option<u64>,
    json: bool,
    formats: &[Format],
    deny_warnings: bool,
    figure_args: &FigureArgs,
) -> Result<()> {
    if formats.is_empty() {
        bail!("--formats: choose at least one of png, npy, csv, json, svg");
    }
    figure_args.parsed()?;
    let wants = |f: Format| formats.contains(&f);
    let (loaded, scene) = io::load_resolved(scene_arg, size, subsources)?;
    let view = figure_args.view(&scene)?;
    print_warnings(&loaded, &scene, deny_warnings)?;
    // The output folder is looked at (and a file in its place refused)
    // before the work.
    let mut staging = io::Staging::new(out)?;
    let started = std::time::Instant::now();
    let rows = scaena::illuminance::work_rows(&scene);
    let pb = progress::bar(rows, 2000);
    let r = render(&scene, Method::Fast, &|n| pb.inc(n as u64));
    progress::finish(&pb);
    let rendered_in = started.elapsed();
    let stem = file_stem(&scene.name);
    let base_of =
        |surface: &scaena::scene::Surface| format!("{stem}_{}", file_stem(&surface.label));
    // Two branches in parallel. One analyses, encodes the display PNGs
    // (the analysis leaves a core free part of the time), then writes the
    // results and the figure, which embeds the same PNG bytes. The other
    // streams the float data (.npy) and the CSV, which need only the
    // render, into the output's temporary folder.
    let (made, staged) = rayon::join(
        || -> Result<_> {
            let ((analysis, fits), pngs) = rayon::join(
                || {
                    rayon::join(
                        || scaena::analysis::analyse(&scene, &r),
                        // The best single point source of each surface:
                        // evidence for the physical verdict, with its
                        // residual map.
                        || scaena::experiment::fit_scene(&scene, &r),
                    )
                },
                || {
                    use rayon::prelude::*;
                    if !wants(Format::Png) && !wants(Format::Svg) {
                        return Ok(Vec::new());
                    }
                    r.surfaces
                        .par_iter()
                        .map(|sr| scaena::encode::surface_png(sr, scene.settings.exposure))
                        .collect::<Result<Vec<_>, String>>()
                },
            );
            let pngs = pngs.map_err(|e| anyhow!(e))?;
            let mut results = scaena::report::results::results(&scene, analysis);
            let residual_name =
                |si: usize| format!("{}_point_fit_residual.npy", base_of(&scene.surfaces[si]));
            results.add_point_fits(
                fits.iter()
                    .map(|(si, f)| {
                        (
                            *si,
                            f.clone(),
                            wants(Format::Npy).then(|| residual_name(*si)),
                        )
                    })
                    .collect(),
            );
            let (results_json, figure) = rayon::join(
                || {
                    (json || wants(Format::Json))
                        .then(|| results.to_json())
                        .transpose()
                },
                || {
                    wants(Format::Svg).then(|| {
                        scaena::figures::scene_figure_in_view(
                            &scene,
                            &r,
                            &results.analysis,
                            &scene.name,
                            &pngs,
                            &view,
                        )
                    })
                },
            );
            Ok((results, pngs, results_json, figure, fits))
        },
        || -> Result<()> {
            for sr in &r.surfaces {
                let surface = &scene.surfaces[sr.surface];
                let base = base_of(surface);
                if wants(Format::Npy) {
                    // Straight from the render into the file.
                    staging.write_with(&format!("{base}.npy"), |w| {
                        scaena::encode::write_surface_npy(sr, w)
                    })?;
                }
                if wants(Format::Csv) {
                    // Large (50 bytes a pixel): streamed, never held whole.
                    staging.write_with(&format!("{base}.csv"), |w| {
                        scaena::encode::write_surface_csv(surface, sr, w)
                    })?;
                }
            }
            Ok(())
        },
    );
    staged?;
    let (results, pngs, results_json, figure, fits) = made?;
    let results_json = results_json.context("results JSON")?;
    let mut files = Outputs::default();
    if wants(Format::Png) {
        for (sr, png) in r.surfaces.iter().zip(&pngs) {
            files.add(
                format!("{}.png", base_of(&scene.surfaces[sr.surface])),
                png.clone(),
            );
        }
    }
    if let (true, Some(text)) = (wants(Format::Json), &results_json) {
        files.add(format!("{stem}_results.json"), text.clone());
    }
    if wants(Format::Npy) {
        // The best point source's residual, scene − fit, luminance Y,
        // float32 H × W in the raw pixel order.
        for (si, f) in &fits {
            let surface = &scene.surfaces[*si];
            files.add(
                format!("{}_point_fit_residual.npy", base_of(surface)),
                scaena::encode::npy_f32(&f.residual, &[f.ny, f.nx]),
            );
        }
    }
    if let Some(figure) = figure {
        // Figures for slides: the scene's figure and each surface's image
        // enlarged with whole pixels, as PNG (the raw PNGs keep one pixel
        // per pixel, in the documented pixel order).
        let mut figures = vec![(format!("{stem}.svg"), figure)];
        for (si, f) in &fits {
            let surface = &scene.surfaces[*si];
            let title = format!("{} — {}", scene.name, surface.label);
            figures.push((
                format!("{}_point_fit.svg", base_of(surface)),
                scaena::figures::point_fit_figure(&scene, *si, f, &title),
            ));
        }
        for (sr, png) in r.surfaces.iter().zip(&pngs) {
            let surface = &scene.surfaces[sr.surface];
            let title = format!("{} — {}", scene.name, surface.label);
            figures.push((
                format!("{}_slide.svg", base_of(surface)),
                scaena::figures::surface_figure_in_view(&scene, sr, png, &title, &view),
            ));
        }
        for ((name, _), png) in figures.iter().zip(figure_pngs(&figures)?) {
            files.add(png_name(name), png);
        }
        let (name, svg) = figures.swap_remove(0);
        files.add(name, svg);
    }
    // The audience view: per camera, linear radiance (.npy) and the
    // display image (.png), named `{stem}_view_{camera}`.
    if !scene.cameras.is_empty() && (wants(Format::Png) || wants(Format::Npy)) {
        let pb = progress::bar(scaena::view::view_rows(&scene), 2000);
        let views = scaena::view::render_views(&scene, &|n| pb.inc(n as u64));
        progress::finish(&pb);
        for img in &views {
            let base = format!(
                "{stem}_{}",
                scaena::view::file_part(&scene.cameras[img.camera])
            );
            if wants(Format::Npy) {
                files.add(format!("{base}.npy"), scaena::view::view_npy(img));
            }
            if wants(Format::Png) {
                let png =
                    scaena::view::view_png(img, scene.settings.exposure).map_err(|e| anyhow!(e))?;
                files.add(format!("{base}.png"), png);
            }
        }
    }
    // A translucent screen: the light it lets through, as seen from behind.
    for sr in &r.surfaces {
        if let Some(img) = scaena::view::behind_image(&scene, sr) {
            let base = format!("{}_behind", base_of(&scene.surfaces[sr.surface]));
            if wants(Format::Npy) {
                files.add(format!("{base}.npy"), scaena::view::view_npy(&img));
            }
            if wants(Format::Png) {
                let png = scaena::view::behind_png(&img, scene.settings.exposure)
                    .map_err(|e| anyhow!(e))?;
                files.add(format!("{base}.png"), png);
            }
        }
    }
    files.stage(&mut staging)?;
    let written = staging.commit()?;
    if let (true, Some(text)) = (json, &results_json) {
        println!("{text}");
    }
    for line in summary(&scene, &results.analysis.verdict, rendered_in) {
        eprintln!("{line}");
    }
    eprintln!("{}", wrote(out, &written));
    Ok(())
}

/// A few lines a person reads after a render.
fn summary(
    scene: &scaena::scene::Scene,
    v: &scaena::analysis::verdict::BothVerdicts,
    took: std::time::Duration,
) -> Vec<String> {
    let count =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let surfaces: Vec<String> = scene
        .surfaces
        .iter()
        .map(|s| format!("{} {} × {} px", s.label, s.nx, s.ny))
        .collect();
    let verdict = |v: &scaena::analysis::verdict::Verdict| {
        if v.paths.is_empty() {
            v.m1.clone()
        } else {
            let paths: Vec<String> = v.paths.iter().map(|p| p.replace('_', " ")).collect();
            format!("{} ({})", v.m1, paths.join(", "))
        }
    };
    let mut lines = vec![
        format!(
            "{}: {}, {}; {} rendered in {}",
            scene.name,
            count(scene.sources.len(), "source", "sources"),
            count(scene.occluders.len(), "occluder", "occluders"),
            surfaces.join(", "),
            progress::duration(took.as_secs_f64())
        ),
        format!(
            "M1, one ideal point source: {} by the physical criteria, {} by the note's rules (v0.1)",
            verdict(&v.physical),
            verdict(&v.note_v0_1)
        ),
    ];
    for e in &v.physical.evidence {
        lines.push(format!("Evidence: {e}"));
    }
    lines
}

/// "wrote 4 files to DIR: a, b, c, d".
fn wrote(out: &Path, written: &[std::path::PathBuf]) -> String {
    let mut names: Vec<String> = written
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .collect();
    names.sort();
    format!(
        "wrote {} file{} to {}: {}",
        names.len(),
        if names.len() == 1 { "" } else { "s" },
        out.display(),
        names.join(", ")
    )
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
    let (loaded, scene) = io::load_resolved(scene_arg, None, None)?;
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
pub fn serve(loaded: io::Loaded, addr: std::net::IpAddr, port: u16) -> Result<()> {
    let initial_scene = page_scene(loaded)?;
    scaena_server::run_blocking(scaena_server::ServerConfig {
        addr,
        port,
        initial_scene,
    })
    .map_err(|e| anyhow!(e))
}

/// The scene the Lab page starts with: validated here (so a bad scene is
/// reported by the command, not in the page), and self-contained (the
/// page reads no files: IES profiles go inline).
fn page_scene(mut loaded: io::Loaded) -> Result<scaena::scene::SceneFile> {
    io::resolve(&loaded)?;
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
    Ok(loaded.file)
}

/// `scaena export-lab`: the Lab as one HTML file that works offline.
pub fn export_lab(loaded: io::Loaded, out: &Path) -> Result<()> {
    let scene = page_scene(loaded)?;
    let html = scaena_server::offline_page(&scene).map_err(|e| anyhow!(e))?;
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .with_context(|| format!("--out {}: not a file name", out.display()))?;
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut files = Outputs::default();
    files.add(name, html);
    for p in files.commit(dir)? {
        println!(
            "wrote {} (open it in a browser: no server, no network needed)",
            p.display()
        );
    }
    Ok(())
}
