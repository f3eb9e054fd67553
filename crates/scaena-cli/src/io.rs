//! Files: reading scenes and the files they refer to (only regular files,
//! never more than a cap), and writing outputs all or nothing
//! ([`outputs`]).

mod outputs;

pub use outputs::{Outputs, Staging};

use anyhow::{Result, anyhow, bail};
use scaena::scene::{
    FileLoader, Format, Scene, SceneFile, Spans, decode_text, parse_json, parse_toml, resolve_scene,
};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Largest scene file read, bytes.
const MAX_SCENE_BYTES: u64 = 16 << 20;

/// Largest file a scene may refer to (an IES profile), bytes.
const MAX_REFERENCED_BYTES: u64 = 4 << 20;

/// Why a file could not be read.
#[derive(Debug)]
pub enum ReadError {
    NotFound,
    /// Something other than a regular file: what it is ("a folder", …).
    NotRegular(&'static str),
    /// Longer than the cap (bytes).
    TooLarge(u64),
    Io(std::io::Error),
}

impl ReadError {
    /// A sentence about `path`.
    pub fn describe(&self, path: &Path) -> String {
        let p = path.display();
        match self {
            ReadError::NotFound => format!("file not found: {p}"),
            ReadError::NotRegular(kind) => {
                format!("{p} is {kind}, not a regular file; only regular files are read")
            }
            ReadError::TooLarge(cap) => format!(
                "{p} is larger than {}, the most SCAENA reads of a file a scene refers to",
                mib(*cap)
            ),
            ReadError::Io(e) => format!("cannot read {p}: {e}"),
        }
    }
}

fn mib(bytes: u64) -> String {
    format!("{} MiB", bytes >> 20)
}

/// What a file that is not a regular file is.
fn kind(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a named pipe (FIFO)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() { "a folder" } else { "not a file" }
}

/// The bytes of the regular file at `path` (symbolic links followed), at
/// most `cap` of them. Devices, pipes, sockets and folders are refused:
/// the file is opened without blocking (a FIFO with no writer cannot hang
/// the open), and what was opened is checked, not the path (a link swapped
/// between a check and the open changes nothing). The cap holds while
/// reading, whatever size the file reports.
pub fn read_regular(path: &Path, cap: u64) -> Result<Vec<u8>, ReadError> {
    let io = |e: std::io::Error| {
        if e.kind() == std::io::ErrorKind::NotFound {
            ReadError::NotFound
        } else {
            ReadError::Io(e)
        }
    };
    // A first look, for a clear message about a socket (which cannot be
    // opened) and to leave devices unopened.
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(ReadError::NotRegular(kind(meta.file_type())));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        let flags = rustix::fs::OFlags::NONBLOCK | rustix::fs::OFlags::NOCTTY;
        options.custom_flags(flags.bits() as i32);
    }
    let file = options.open(path).map_err(io)?;
    // What was opened is what counts.
    let meta = file.metadata().map_err(ReadError::Io)?;
    if !meta.is_file() {
        return Err(ReadError::NotRegular(kind(meta.file_type())));
    }
    let mut bytes = Vec::with_capacity(meta.len().min(cap) as usize);
    file.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > cap {
        return Err(ReadError::TooLarge(cap));
    }
    Ok(bytes)
}

/// Reads files referenced by a scene relative to the scene's folder.
pub struct DirLoader(pub PathBuf);

impl FileLoader for DirLoader {
    fn load(&self, path: &str) -> Result<String, String> {
        let p = self.0.join(path);
        let bytes = read_regular(&p, MAX_REFERENCED_BYTES).map_err(|e| e.describe(&p))?;
        String::from_utf8(bytes).map_err(|e| {
            format!(
                "{} is not UTF-8 text (byte {})",
                p.display(),
                e.utf8_error().valid_up_to()
            )
        })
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
    let bytes = read_regular(path, MAX_SCENE_BYTES).map_err(|e| match e {
        ReadError::NotFound if !looks_like_a_path(arg) => anyhow!(
            "\"{arg}\" is neither a scene file nor a preset (presets: {})",
            scaena::presets::names()
        ),
        ReadError::NotRegular(kind) => {
            anyhow!("{arg} is {kind}, not a regular file; a scene must be a .toml or .json file")
        }
        ReadError::TooLarge(cap) => anyhow!("{arg}: a scene file may be at most {}", mib(cap)),
        e => anyhow!(e.describe(path)),
    })?;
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

/// A name the user meant as a file (a folder part or a scene extension),
/// rather than a mistyped preset.
fn looks_like_a_path(arg: &str) -> bool {
    let p = Path::new(arg);
    p.components().count() > 1
        || p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("toml") || e.eq_ignore_ascii_case("json"))
}

/// Validate a loaded file into a scene.
pub fn resolve(l: &Loaded) -> Result<Scene> {
    resolve_scene(&l.file, &DirLoader(l.base.clone()))
        .map_err(|e| anyhow!(l.spans.locate(e).in_file(&l.origin)))
}

/// Read a scene file or preset, apply `--size` / `--subsources`, and
/// validate it into a scene (what `render`, `animate` and `check` start
/// with).
pub fn load_resolved(
    arg: &str,
    size: Option<(u64, u64)>,
    subsources: Option<u64>,
) -> Result<(Loaded, Scene)> {
    let mut loaded = load_scene_file(arg)?;
    loaded.file.apply_overrides(size, subsources);
    let scene = resolve(&loaded)?;
    Ok((loaded, scene))
}
