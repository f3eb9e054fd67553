//! Files: reading scenes, writing outputs atomically.

use anyhow::{Context, Result, anyhow, bail};
use scaena::scene::{
    FileLoader, Format, Scene, SceneFile, Spans, decode_text, parse_json, parse_toml, resolve_scene,
};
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
    /// Where each value is in the text, for errors and warnings.
    pub spans: Spans,
}

/// Read and parse a scene file or preset (syntax and types only).
pub fn load_scene_file(arg: &str) -> Result<Loaded> {
    if let Some(p) = scaena::presets::find(arg) {
        let file = parse_toml(p.toml).map_err(|e| anyhow!("preset {arg}: {e}"))?;
        return Ok(Loaded {
            origin: format!("preset {arg}"),
            file,
            base: PathBuf::from("."),
            spans: Spans::of(p.toml, Format::Toml),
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
    let text = decode_text(&bytes).map_err(|e| anyhow!(e.in_file(arg)))?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let format = match ext.as_str() {
        "toml" => Format::Toml,
        "json" => Format::Json,
        _ => bail!("{arg}: a scene file must end in .toml or .json"),
    };
    let parsed = match format {
        Format::Toml => parse_toml(text),
        Format::Json => parse_json(text),
    };
    let file = parsed.map_err(|e| anyhow!(e.in_file(arg)))?;
    let base = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    Ok(Loaded {
        origin: arg.to_string(),
        file,
        base,
        spans: Spans::of(text, format),
    })
}

/// Validate a loaded file into a scene.
pub fn resolve(l: &Loaded) -> Result<Scene> {
    resolve_scene(&l.file, &DirLoader(l.base.clone()))
        .map_err(|e| anyhow!(l.spans.locate(e).in_file(&l.origin)))
}

/// Streams the content of one output file, unbuffered: it should write in
/// large pieces.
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

    /// Write every file under its temporary name in `staging`.
    pub fn stage(self, staging: &mut Staging) -> Result<()> {
        for (name, content) in self.files {
            staging.write(&name, content)?;
        }
        Ok(())
    }

    pub fn commit(self, dir: &Path) -> Result<Vec<PathBuf>> {
        let mut staging = Staging::new(dir)?;
        self.stage(&mut staging)?;
        staging.commit()
    }
}

/// Output files on their way into a folder, all or nothing: each is written
/// to a temporary name in the folder as soon as it is ready (so that large
/// files can be written while other work goes on), and all are renamed
/// into place by [`Staging::commit`]. Dropped without a commit — an error
/// anywhere on the way — it removes its temporary files, and the folder if
/// it made it.
pub struct Staging {
    dir: PathBuf,
    made_dir: bool,
    /// (temporary, final) paths.
    temps: Vec<(PathBuf, PathBuf)>,
    committed: bool,
}

impl Staging {
    pub fn new(dir: &Path) -> Result<Staging> {
        let existed = dir.exists();
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(Staging {
            dir: dir.to_path_buf(),
            made_dir: !existed,
            temps: Vec::new(),
            committed: false,
        })
    }

    fn write(&mut self, name: &str, content: Content) -> Result<()> {
        let tmp = self.dir.join(format!(".{name}.{}.tmp", std::process::id()));
        // Registered first, so that a failed write is removed too.
        self.temps.push((tmp.clone(), self.dir.join(name)));
        let written = match content {
            Content::Bytes(bytes) => std::fs::write(&tmp, bytes),
            // Straight into the file: the streamed outputs (.npy, CSV) come
            // in pieces of tens of kilobytes, which a buffer would only copy.
            Content::Writer(write) => std::fs::File::create(&tmp).and_then(|mut f| write(&mut f)),
        };
        written.map_err(|e| anyhow!("cannot write {}: {e}", tmp.display()))
    }

    /// A file streamed by `write`, written now under its temporary name
    /// (into the file itself, unbuffered: `write` should write large pieces,
    /// as the .npy and CSV encoders do).
    pub fn write_with(
        &mut self,
        name: &str,
        write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
    ) -> Result<()> {
        self.write(name, Content::Writer(Box::new(write)))
    }

    /// Rename every staged file into place.
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        let mut done = Vec::new();
        let temps = std::mem::take(&mut self.temps);
        for (i, (tmp, fin)) in temps.iter().enumerate() {
            // An older file of the same name goes first. Renaming over it
            // would make ext4 write the new file's data out there and then
            // (its guard for programs that replace files without fsync):
            // 20–25 ms for a render's 19 MB, a quarter of the whole run.
            // No reader ever sees a partial file either way; for a moment
            // there is none.
            let _ = std::fs::remove_file(fin);
            if let Err(e) = std::fs::rename(tmp, fin) {
                // The rest are removed by `drop`.
                self.temps = temps[i..].to_vec();
                return Err(anyhow!("cannot move {} into place: {e}", fin.display()));
            }
            done.push(fin.clone());
        }
        self.committed = true;
        Ok(done)
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        for (tmp, _) in &self.temps {
            let _ = std::fs::remove_file(tmp);
        }
        if self.made_dir {
            // Leave nothing behind: not even the folder we made.
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

#[cfg(test)]
#[path = "../tests/support/mod.rs"]
mod test_support;

#[cfg(test)]
mod tests {
    use super::test_support::files as listing;
    use super::*;

    #[test]
    fn staged_files_appear_only_on_commit() -> Result<()> {
        let root = tempfile::tempdir()?;
        let dir = root.path().join("out");
        let mut staging = Staging::new(&dir)?;
        staging.write_with("a.csv", |w| w.write_all(b"x,y\n"))?;
        let mut files = Outputs::default();
        files.add("b.json", "{}");
        files.stage(&mut staging)?;
        // Written, but only under temporary (hidden) names.
        assert!(
            listing(&dir)
                .iter()
                .all(|n| n.starts_with('.') && n.ends_with(".tmp"))
        );
        let done = staging.commit()?;
        assert_eq!(done.len(), 2);
        assert_eq!(listing(&dir), ["a.csv", "b.json"]);
        assert_eq!(std::fs::read_to_string(dir.join("a.csv"))?, "x,y\n");
        Ok(())
    }

    #[test]
    fn a_commit_replaces_older_files_of_the_same_name() -> Result<()> {
        let root = tempfile::tempdir()?;
        let dir = root.path().join("out");
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join("a.csv"), "old, and longer than the new one\n")?;
        std::fs::write(dir.join("keep.txt"), "mine")?;
        let mut staging = Staging::new(&dir)?;
        staging.write_with("a.csv", |w| w.write_all(b"new\n"))?;
        staging.commit()?;
        assert_eq!(std::fs::read_to_string(dir.join("a.csv"))?, "new\n");
        assert_eq!(listing(&dir), ["a.csv", "keep.txt"]);
        Ok(())
    }

    #[test]
    fn a_staging_dropped_without_commit_leaves_nothing() -> Result<()> {
        let root = tempfile::tempdir()?;
        let dir = root.path().join("out");
        {
            let mut staging = Staging::new(&dir)?;
            staging.write_with("a.csv", |w| w.write_all(b"x\n"))?;
            // A writer that fails half-way.
            let failed = staging.write_with("b.csv", |w| {
                w.write_all(b"partial")?;
                Err(std::io::Error::other("disk full"))
            });
            assert!(failed.is_err());
        }
        assert!(!dir.exists(), "left {:?}", listing(&dir));
        // In a folder that existed before, only its own files go.
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join("keep.txt"), "mine")?;
        {
            let mut staging = Staging::new(&dir)?;
            staging.write_with("a.csv", |w| w.write_all(b"x\n"))?;
        }
        assert_eq!(listing(&dir), ["keep.txt"]);
        Ok(())
    }
}
