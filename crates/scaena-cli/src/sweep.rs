//! `scaena sweep`: vary fields of a scene, measure, plot against the law.
//! Thin: reads the scene (or sweep file), calls `scaena::experiment`, writes
//! `sweep.csv`, `sweep.svg`, `sweep.png` and `sweep.md` all or nothing.

use crate::io::{self, Outputs};
use anyhow::{Result, anyhow, bail};
use scaena::experiment::sweep::{self, SweepFile, SweepSpec, Vary};
use scaena::experiment::{Measure, plot};
use std::path::{Path, PathBuf};

/// What the command line gave.
pub struct Args {
    pub target: String,
    pub vary: Vec<String>,
    pub zip: bool,
    pub measure: Vec<String>,
    pub out: PathBuf,
    pub size: Option<(u64, u64)>,
    pub subsources: Option<u64>,
}

/// Whether `path` is a sweep file (a TOML file with `[[vary]]`) rather than
/// a scene.
fn is_sweep_file(path: &Path) -> bool {
    if path.extension().and_then(|e| e.to_str()) != Some("toml") || !path.is_file() {
        return false;
    }
    read_sweep_file(path).is_ok_and(|t| SweepFile::looks_like(&t))
}

/// `scaena sweep`.
pub fn run(a: Args) -> Result<()> {
    let (mut loaded, spec, size, subsources) = if is_sweep_file(Path::new(&a.target)) {
        if !a.vary.is_empty() || !a.measure.is_empty() || a.zip {
            bail!(
                "{}: a sweep file says what to vary and measure; give either the file or --vary/--measure",
                a.target
            );
        }
        let text = read_sweep_file(Path::new(&a.target))?;
        let file = SweepFile::parse(&text).map_err(|e| anyhow!("{}:{e}", a.target))?;
        let spec = file.spec().map_err(|e| anyhow!("{}: {e}", a.target))?;
        let base = Path::new(&a.target).parent().unwrap_or(Path::new("."));
        let scene_arg = if scaena::presets::find(&file.scene).is_some() {
            file.scene.clone()
        } else {
            base.join(&file.scene).to_string_lossy().into_owned()
        };
        let mut loaded = io::load_scene_file(&scene_arg)?;
        loaded.file = file
            .apply_set(&loaded.file)
            .map_err(|e| anyhow!("{}: set: {e}", a.target))?;
        let size = a.size.or(file.size.map(|[w, h]| (w, h)));
        (loaded, spec, size, a.subsources.or(file.subsources))
    } else {
        let varies = a
            .vary
            .iter()
            .map(|v| Vary::parse(v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| anyhow!("--vary {e}"))?;
        let mut measures = Vec::new();
        for m in &a.measure {
            measures.extend(Measure::parse_list(m).map_err(|e| anyhow!("--measure {e}"))?);
        }
        let title = match varies.first() {
            Some(v) => format!("{} against {}", a.target, v.path.text),
            None => a.target.clone(),
        };
        let spec = SweepSpec::new(title, String::new(), varies, a.zip, measures)
            .map_err(|e| anyhow!("{e}"))?;
        (io::load_scene_file(&a.target)?, spec, a.size, a.subsources)
    };
    loaded.file.apply_overrides(size, subsources);
    // The scene as given must be valid before anything is varied.
    io::resolve(&loaded)?;
    let planned = sweep::plan(&loaded.file, &io::DirLoader(loaded.base.clone()), &spec)
        .map_err(|e| anyhow!("{}: {e}", loaded.origin))?;
    let pb = crate::progress::bar(planned.len(), 2);
    pb.set_prefix("sweeping");
    let result = sweep::run(&loaded.file, planned, &spec, &|| pb.inc(1))
        .map_err(|e| anyhow!("{}: {e}", loaded.origin))?;
    pb.finish_and_clear();
    let svg = plot::svg(&result);
    // For slides: the plot as PNG, rasterised from the SVG at 2 pixels per
    // SVG pixel with the figures' shipped font.
    let png =
        scaena::figures::raster::svg_to_png(&svg, 2.0).map_err(|e| anyhow!("sweep.png: {e}"))?;
    let mut files = Outputs::default();
    files.add("sweep.csv", result.csv());
    files.add("sweep.md", result.markdown());
    files.add("sweep.svg", svg);
    files.add("sweep.png", png);
    let written = files.commit(&a.out)?;
    eprintln!("{}: {} runs", result.spec.title, result.runs.len());
    for f in result.findings() {
        eprintln!("  {}", f.replace('`', ""));
    }
    eprintln!("wrote {} files to {}", written.len(), a.out.display());
    Ok(())
}

/// A sweep file: a regular file of at most 1 MiB of UTF-8 text.
fn read_sweep_file(path: &Path) -> Result<String> {
    use std::io::Read;
    const MAX: u64 = 1 << 20;
    let f = std::fs::File::open(path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    if !f.metadata().map(|m| m.is_file()).unwrap_or(false) {
        bail!("{}: not a regular file", path.display());
    }
    let mut bytes = Vec::new();
    f.take(MAX + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX {
        bail!("{}: a sweep file may be at most 1 MiB", path.display());
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow!(
            "{}: not UTF-8 text (byte {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}
