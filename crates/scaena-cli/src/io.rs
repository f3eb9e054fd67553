//! Files: reading scenes, writing outputs atomically.

use anyhow::{Context, Result, anyhow, bail};
use scaena::scene::{FileLoader, Scene, SceneFile, parse_json, parse_toml, resolve_scene};
use std::path::{Path, PathBuf};

/// Largest scene file read, bytes.
const MAX_SCENE_BYTES: u64 = 16 << 20;

/// Reads files referenced by a scene relative to the scene's folder.
pub struct DirLoader(pub PathBuf);

impl FileLoader for DirLoader {
    fn load(&self, path: &str) -> Result<String, String> {
        let p = self.0.join(path);
        let meta =
            std::fs::metadata(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
        if meta.len() > 4 << 20 {
            return Err(format!("{} is larger than 4 MiB", p.display()));
        }
        std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))
    }
}

/// A scene file as read, with where it came from.
pub struct Loaded {
    pub origin: String,
    pub file: SceneFile,
    pub base: PathBuf,
}

/// Read and parse a scene file or preset (syntax and types only).
pub fn load_scene_file(arg: &str) -> Result<Loaded> {
    if let Some(p) = scaena::presets::find(arg) {
        let file = parse_toml(p.toml).map_err(|e| anyhow!("preset {arg}: {e}"))?;
        return Ok(Loaded {
            origin: format!("preset {arg}"),
            file,
            base: PathBuf::from("."),
        });
    }
    let path = Path::new(arg);
    if !path.exists() {
        bail!(
            "\"{arg}\" is neither a scene file nor a preset (presets: {})",
            scaena::presets::names()
        );
    }
    let meta = std::fs::metadata(path).with_context(|| format!("cannot read {arg}"))?;
    if !meta.is_file() {
        bail!("{arg} is not a file");
    }
    if meta.len() > MAX_SCENE_BYTES {
        bail!(
            "{arg}: a scene file may be at most {} MiB",
            MAX_SCENE_BYTES >> 20
        );
    }
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {arg}"))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        anyhow!(
            "{arg}: not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        )
    })?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let parsed = match ext.as_str() {
        "toml" => parse_toml(&text),
        "json" => parse_json(&text),
        _ => bail!("{arg}: a scene file must end in .toml or .json"),
    };
    let file = parsed.map_err(|e| anyhow!("{arg}:{}", prefix_location(&e)))?;
    let base = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    Ok(Loaded {
        origin: arg.to_string(),
        file,
        base,
    })
}

fn prefix_location(e: &scaena::SceneError) -> String {
    match &e.location {
        scaena::Location::Text { line, column } => format!("{line}:{column}: {}", e.message),
        scaena::Location::Field(f) => format!(" {f}: {}", e.message),
    }
}

/// Validate a loaded file into a scene.
pub fn resolve(l: &Loaded) -> Result<Scene> {
    resolve_scene(&l.file, &DirLoader(l.base.clone()))
        .map_err(|e| anyhow!("{}:{}", l.origin, prefix_location(&e)))
}

/// Streams the content of one output file.
type WriteFn<'a> = Box<dyn FnOnce(&mut dyn std::io::Write) -> std::io::Result<()> + 'a>;

/// What goes into one output file.
enum Content<'a> {
    Bytes(Vec<u8>),
    /// Streamed into the file (large text outputs such as the CSV).
    Writer(WriteFn<'a>),
}

/// Files to write, all or nothing: every file is written to a temporary
/// name in the output folder first, then renamed into place.
#[derive(Default)]
pub struct Outputs<'a> {
    files: Vec<(String, Content<'a>)>,
}

impl<'a> Outputs<'a> {
    pub fn add(&mut self, name: impl Into<String>, bytes: impl Into<Vec<u8>>) {
        self.files.push((name.into(), Content::Bytes(bytes.into())));
    }

    /// A file whose content is streamed by `write` when the outputs are
    /// committed.
    pub fn add_writer(
        &mut self,
        name: impl Into<String>,
        write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()> + 'a,
    ) {
        self.files
            .push((name.into(), Content::Writer(Box::new(write))));
    }

    pub fn commit(self, dir: &Path) -> Result<Vec<PathBuf>> {
        let existed = dir.exists();
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let result = self.write_all(dir);
        if result.is_err() && !existed {
            // Leave nothing behind: not even the folder we made.
            let _ = std::fs::remove_dir(dir);
        }
        result
    }

    fn write_all(self, dir: &Path) -> Result<Vec<PathBuf>> {
        let pid = std::process::id();
        let mut temps = Vec::new();
        for (name, content) in self.files {
            let tmp = dir.join(format!(".{name}.{pid}.tmp"));
            let written = match content {
                Content::Bytes(bytes) => std::fs::write(&tmp, bytes),
                Content::Writer(write) => std::fs::File::create(&tmp).and_then(|f| {
                    use std::io::Write;
                    let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
                    write(&mut w)?;
                    w.flush()
                }),
            };
            if let Err(e) = written {
                for (t, _) in &temps {
                    let _ = std::fs::remove_file(t);
                }
                let _ = std::fs::remove_file(&tmp);
                return Err(anyhow!("cannot write {}: {e}", tmp.display()));
            }
            temps.push((tmp, dir.join(name)));
        }
        let mut done = Vec::new();
        for (i, (tmp, fin)) in temps.iter().enumerate() {
            if let Err(e) = std::fs::rename(tmp, fin) {
                for (t, _) in &temps[i..] {
                    let _ = std::fs::remove_file(t);
                }
                return Err(anyhow!("cannot move {} into place: {e}", fin.display()));
            }
            done.push(fin.clone());
        }
        Ok(done)
    }
}
