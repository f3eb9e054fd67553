//! Writing a run's outputs into a folder, all or nothing, and never through
//! a link someone planted.
//!
//! Every output is first written into a fresh temporary folder with an
//! unpredictable name, created exclusively and readable by its owner only,
//! each file created new (`O_EXCL`, so no link is ever followed) and synced.
//! Then the set is committed:
//!
//! - **Swap**, when the output folder is missing or is a folder SCAENA made
//!   (it holds [`MARKER`], or only an earlier version's outputs, and no
//!   sub-folder): the temporary folder is its
//!   sibling (`.{out}.scaena-tmp-XXXXXXXXXXXX`). The files of the old folder
//!   that the new set does not replace (other scenes' outputs, a file the
//!   user put there) are hard-linked into it, and the two folders are
//!   exchanged in one step (`renameat2(RENAME_EXCHANGE)`). After any failure
//!   or kill the folder holds the complete old set or the complete new set.
//!   The old folder is then emptied of what SCAENA wrote or linked, and
//!   removed.
//! - **In place**, in a folder SCAENA did not make (`--out .`, a folder of
//!   the user's): the temporary folder is inside it
//!   (`.scaena-tmp-XXXXXXXXXXXX`). The old files are hard-linked aside, then
//!   the new ones renamed over them one by one (each rename is atomic); a
//!   failure puts the old ones back. Nothing but the outputs' own names is
//!   touched.
//!
//! Temporary folders of earlier runs that were killed are removed at the
//! start of the next run into the same place: each run holds a lock on its
//! own, so a run never removes the temporaries of a run still going.

use anyhow::{Result, anyhow, bail};
use std::collections::BTreeSet;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The file that marks a folder SCAENA made, listing the files SCAENA
/// wrote in it.
pub const MARKER: &str = ".scaena-outputs";

/// How temporary folders are named (after the output folder's name for
/// the sibling of a swap).
const TMP_TAG: &str = ".scaena-tmp-";

/// Where the old files wait, inside an in-place temporary folder.
const OLD: &str = "old";

/// Streams the content of one output file, unbuffered: it should write in
/// large pieces.
type WriteFn<'a> = Box<dyn FnOnce(&mut dyn Write) -> std::io::Result<()> + 'a>;

/// What goes into one output file.
enum Content<'a> {
    Bytes(Vec<u8>),
    /// Streamed into the file (large outputs such as the CSV).
    Writer(WriteFn<'a>),
}

/// Files to write, all or nothing (see the module's documentation).
#[derive(Default)]
pub struct Outputs<'a> {
    files: Vec<(String, Content<'a>)>,
}

impl<'a> Outputs<'a> {
    pub fn add(&mut self, name: impl Into<String>, bytes: impl Into<Vec<u8>>) {
        self.files.push((name.into(), Content::Bytes(bytes.into())));
    }

    /// Write every file into `staging`.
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

/// How the set gets into the folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Built in a sibling folder, then exchanged with the output folder
    /// (or renamed to it when there is none yet).
    Swap,
    /// Built inside the output folder, then each file renamed into place.
    InPlace,
}

/// A step of [`Staging::commit`], for tests that make it fail or stop there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Before anything in the output folder is touched.
    Prepare,
    /// (Swap) Just before the folders are exchanged.
    Swap,
    /// (In place) Just before the i-th file is renamed into place.
    Replace(usize),
    /// After the new set is in place, before the temporaries are removed.
    Clean,
}

/// What a test makes a step do.
#[cfg_attr(not(test), allow(dead_code))]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Act {
    Go,
    /// Fail with an error, as a full disk would.
    Fail,
    /// Stop dead, leaving everything as it is, as `kill -9` would.
    Kill,
    /// (At [`Step::Swap`]) Find that the file system cannot exchange
    /// folders.
    Unsupported,
}

/// Output files on their way into a folder, all or nothing: each is
/// written as soon as it is ready (so that large files can be written
/// while other work goes on), and all are committed together by
/// [`Staging::commit`]. Dropped without a commit (an error anywhere on the
/// way), it removes its temporaries and any folder it made.
pub struct Staging {
    out: PathBuf,
    mode: Mode,
    /// The temporary folder (`None` once disarmed).
    stage: Option<tempfile::TempDir>,
    /// Held for the run: a lock on the temporary folder, so that another
    /// run does not take it for a stale one.
    _lock: File,
    names: Vec<String>,
    /// Files written but not yet synced (each with its final path), synced
    /// together (in parallel) before the commit.
    unsynced: Vec<(File, PathBuf)>,
    /// Parent folders of `out` that this run created, deepest last.
    made: Vec<PathBuf>,
    committed: bool,
}

fn parent_of(out: &Path) -> PathBuf {
    match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The output folder's own name, if it has one that can be renamed
/// (not `.`, `..` or `/`).
fn own_name(out: &Path) -> Option<&std::ffi::OsStr> {
    match out.components().next_back()? {
        std::path::Component::Normal(n) => Some(n),
        _ => None,
    }
}

fn not_a_folder(out: &Path, what: &str) -> anyhow::Error {
    anyhow!(
        "--out {}: {what}; --out names a folder to write into (made if missing)",
        out.display()
    )
}

impl Staging {
    pub fn new(out: &Path) -> Result<Staging> {
        if out.as_os_str().is_empty() {
            bail!("--out: give the name of a folder");
        }
        let parent = parent_of(out);
        let mut made = Vec::new();
        let mode = match fs::symlink_metadata(out) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                // Make the parents (remembering which), not the folder:
                // it appears whole at the commit.
                let mut missing = Vec::new();
                let mut p = parent.as_path();
                while !p.as_os_str().is_empty() && fs::symlink_metadata(p).is_err() {
                    missing.push(p.to_path_buf());
                    p = p.parent().unwrap_or(Path::new(""));
                }
                fs::create_dir_all(&parent)
                    .map_err(|e| anyhow!("cannot create {}: {e}", parent.display()))?;
                missing.reverse();
                made = missing;
                if own_name(out).is_some() {
                    Mode::Swap
                } else {
                    fs::create_dir_all(out)
                        .map_err(|e| anyhow!("cannot create {}: {e}", out.display()))?;
                    Mode::InPlace
                }
            }
            Err(e) => bail!("--out {}: {e}", out.display()),
            Ok(m) if m.file_type().is_symlink() => match fs::metadata(out) {
                // The user's link to a folder: written into, never replaced.
                Ok(t) if t.is_dir() => Mode::InPlace,
                Ok(_) => return Err(not_a_folder(out, "a link to a file of that name exists")),
                Err(_) => return Err(not_a_folder(out, "a link of that name leads nowhere")),
            },
            Ok(m) if m.is_dir() => {
                remove_earlier_temporaries(out);
                if swappable(out, &parent) {
                    Mode::Swap
                } else {
                    Mode::InPlace
                }
            }
            Ok(_) => return Err(not_a_folder(out, "a file of that name exists")),
        };
        let in_place = || {
            remove_stale(out, TMP_TAG);
            temp_dir(out, TMP_TAG)
        };
        let (mode, stage) = match mode {
            Mode::Swap => {
                let name = own_name(out).unwrap_or_default().to_string_lossy();
                let prefix = format!(".{name}{TMP_TAG}");
                remove_stale(&parent, &prefix);
                match temp_dir(&parent, &prefix) {
                    Ok(stage) => (Mode::Swap, stage),
                    // A folder SCAENA made in a parent no longer writable:
                    // written into, file by file.
                    Err(_) if out.is_dir() => (Mode::InPlace, in_place()?),
                    Err(e) => return Err(e),
                }
            }
            Mode::InPlace => (Mode::InPlace, in_place()?),
        };
        let lock = File::open(stage.path())
            .map_err(|e| anyhow!("cannot open {}: {e}", stage.path().display()))?;
        if !try_lock(&lock) {
            bail!("cannot lock {}", stage.path().display());
        }
        Ok(Staging {
            out: out.to_path_buf(),
            mode,
            stage: Some(stage),
            _lock: lock,
            names: Vec::new(),
            unsynced: Vec::new(),
            made,
            committed: false,
        })
    }

    fn stage_path(&self) -> Result<PathBuf> {
        self.stage
            .as_ref()
            .map(|s| s.path().to_path_buf())
            .ok_or_else(|| anyhow!("the outputs were already committed"))
    }

    fn write(&mut self, name: &str, content: Content) -> Result<()> {
        check_name(name)?;
        if self.names.iter().any(|n| n == name) {
            bail!("two outputs would both be named {name}");
        }
        let fin = self.out.join(name);
        let path = self.stage_path()?.join(name);
        let fail = |e: std::io::Error| anyhow!("cannot write {}: {e}", fin.display());
        // A new file (never an existing one, never through a link).
        let mut f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .map_err(fail)?;
        self.names.push(name.to_string());
        match content {
            Content::Bytes(bytes) => {
                f.write_all(&bytes).map_err(fail)?;
                // Synced with the others at the commit.
                self.unsynced.push((f, fin));
                Ok(())
            }
            // Straight into the file: the streamed outputs (.npy, CSV) come
            // in pieces of tens of kilobytes, which a buffer would only copy.
            // Large, so synced now (while other work goes on).
            Content::Writer(write) => {
                write(&mut f).map_err(fail)?;
                f.sync_all().map_err(fail)
            }
        }
    }

    /// A file streamed by `write`, written now into the temporary folder
    /// (into the file itself, unbuffered: `write` should write large
    /// pieces, as the .npy and CSV encoders do).
    pub fn write_with(
        &mut self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<()> {
        self.write(name, Content::Writer(Box::new(write)))
    }

    /// Put every written file into place, together; the paths written.
    pub fn commit(self) -> Result<Vec<PathBuf>> {
        self.commit_with(&|_| Act::Go)
    }

    /// [`Staging::commit`], asking `hook` before each step what to do.
    pub fn commit_with(mut self, hook: &dyn Fn(Step) -> Act) -> Result<Vec<PathBuf>> {
        let stage = self.stage_path()?;
        // No folder may stand where an output goes: found before anything
        // is replaced.
        for name in &self.names {
            let fin = self.out.join(name);
            if fs::symlink_metadata(&fin).is_ok_and(|m| m.is_dir()) {
                bail!(
                    "cannot write {}: a folder of that name is in the way; move it or choose another --out",
                    fin.display()
                );
            }
        }
        // Every file on disk before it can replace anything (the journal
        // commits of parallel syncs are shared).
        {
            use rayon::prelude::*;
            std::mem::take(&mut self.unsynced)
                .par_iter()
                .try_for_each(|(f, fin)| {
                    f.sync_all()
                        .map_err(|e| anyhow!("cannot write {}: {e}", fin.display()))
                })?;
        }
        self.act(hook(Step::Prepare))?;
        match self.mode {
            Mode::Swap => self.swap(&stage, hook)?,
            Mode::InPlace => self.replace(&stage, hook)?,
        }
        self.committed = true;
        Ok(self.names.iter().map(|n| self.out.join(n)).collect())
    }

    /// Carry out a test's [`Act`].
    fn act(&mut self, act: Act) -> Result<()> {
        match act {
            Act::Go => Ok(()),
            Act::Fail | Act::Unsupported => bail!("a step of the commit failed (test)"),
            Act::Kill => {
                // Leave everything where it is, as a killed process would.
                self.disarm();
                self.committed = true;
                bail!("killed (test)")
            }
        }
    }

    /// Forget the temporary folder (it is no longer ours to remove).
    fn disarm(&mut self) {
        if let Some(s) = self.stage.take() {
            let _ = s.keep();
        }
    }

    fn swap(&mut self, stage: &Path, hook: &dyn Fn(Step) -> Act) -> Result<()> {
        let out = self.out.clone();
        let parent = parent_of(&out);
        let io = |what: &str, e: std::io::Error| anyhow!("cannot {what}: {e}");
        // As it is now (another run may have made it meanwhile).
        let existed = fs::symlink_metadata(&out).is_ok();
        if existed && !swappable(&out, &parent) {
            bail!(
                "{} appeared during the run and is not a folder SCAENA made; run again",
                out.display()
            );
        }
        // The files SCAENA wrote in the folder, for whoever cleans up.
        let mut ours: BTreeSet<String> = self.names.iter().cloned().collect();
        // The old folder's other files come along (hard links: no copy).
        let mut carried = Vec::new();
        if existed {
            let listed = read_marker(&out);
            let entries = fs::read_dir(&out).map_err(|e| io("read the output folder", e))?;
            for entry in entries {
                let entry = entry.map_err(|e| io("read the output folder", e))?;
                let name = entry.file_name();
                let name_s = name.to_string_lossy().into_owned();
                if name_s == MARKER || ours.contains(&name_s) {
                    continue;
                }
                let meta = entry
                    .metadata()
                    .map_err(|e| io("read the output folder", e))?;
                if meta.is_dir() {
                    bail!(
                        "a folder appeared in {} while writing; run again",
                        out.display()
                    );
                }
                fs::hard_link(entry.path(), stage.join(&name)).map_err(|e| {
                    io(
                        &format!("keep {} in the new set", entry.path().display()),
                        e,
                    )
                })?;
                if listed.contains(&name_s) {
                    ours.insert(name_s);
                }
                carried.push((name, identity(&meta)));
            }
        }
        write_marker(stage, &ours).map_err(|e| io("write the list of outputs", e))?;
        sync_dir(stage).map_err(|e| io("sync the new outputs", e))?;
        // The folder keeps its permissions; a new one gets the usual ones.
        let mode = match fs::metadata(&out) {
            Ok(m) if existed => Some(m.permissions()),
            _ => default_dir_permissions(),
        };
        if let Some(mode) = mode {
            fs::set_permissions(stage, mode).map_err(|e| io("set the folder's permissions", e))?;
        }
        let swapped = match hook(Step::Swap) {
            Act::Unsupported => Err(std::io::ErrorKind::Unsupported.into()),
            act => {
                self.act(act)?;
                if existed {
                    exchange(stage, &out)
                } else {
                    rename_new(stage, &out)
                }
            }
        };
        match swapped {
            Ok(()) => {}
            // A file system that cannot exchange folders: file by file.
            Err(e) if existed && unsupported(&e) => return self.replace(stage, hook),
            Err(e) => bail!("cannot put the outputs in place at {}: {e}", out.display()),
        }
        // From here the new set is in place; the temporary name holds the
        // old folder (or nothing), which this run now clears itself.
        self.disarm();
        let _ = sync_dir(&parent);
        if hook(Step::Clean) == Act::Kill {
            return Ok(());
        }
        if existed && !clear_old(stage, &out, &self.names, &carried) {
            eprintln!(
                "note: {} holds files that appeared during the run; they are kept there",
                stage.display()
            );
        }
        Ok(())
    }

    fn replace(&mut self, stage: &Path, hook: &dyn Fn(Step) -> Act) -> Result<()> {
        let out = self.out.clone();
        let old = stage.join(OLD);
        fs::create_dir(&old).map_err(|e| anyhow!("cannot write into {}: {e}", out.display()))?;
        // The old files, kept aside (hard links) until the new ones are in.
        let mut kept = Vec::new();
        for name in &self.names {
            let fin = out.join(name);
            let had = fs::symlink_metadata(&fin).is_ok();
            if had {
                fs::hard_link(&fin, old.join(name))
                    .map_err(|e| anyhow!("cannot keep {} aside: {e}", fin.display()))?;
            }
            kept.push(had);
        }
        sync_dir(stage).map_err(|e| anyhow!("cannot sync {}: {e}", stage.display()))?;
        let names = self.names.clone();
        for (i, name) in names.iter().enumerate() {
            let fin = out.join(name);
            let done = match self.act(hook(Step::Replace(i))) {
                Err(e) if self.committed => return Err(e),
                Err(e) => Err(e),
                Ok(()) => fs::rename(stage.join(name), &fin)
                    .map_err(|e| anyhow!("cannot move {} into place: {e}", fin.display())),
            };
            if let Err(e) = done {
                // Back to the old set.
                for (n, had) in names.iter().zip(&kept).take(i) {
                    if *had {
                        let _ = fs::rename(old.join(n), out.join(n));
                    } else {
                        let _ = fs::remove_file(out.join(n));
                    }
                }
                return Err(e);
            }
        }
        let _ = sync_dir(&out);
        if hook(Step::Clean) == Act::Kill {
            self.disarm();
        }
        // The old files and the temporary folder go with `stage`'s drop.
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        // The temporary folder first, then the parents this run made.
        drop(self.stage.take());
        if !self.committed {
            for p in self.made.iter().rev() {
                let _ = fs::remove_dir(p);
            }
        }
    }
}

/// A fresh temporary folder `prefix` + 12 random characters in `place`,
/// made exclusively, readable by its owner only.
fn temp_dir(place: &Path, prefix: &str) -> Result<tempfile::TempDir> {
    tempfile::Builder::new()
        .prefix(prefix)
        .rand_bytes(12)
        .tempdir_in(place)
        .map_err(|e| anyhow!("cannot write into {}: {e}", place.display()))
}

/// An output's name must be a plain file name.
fn check_name(name: &str) -> Result<()> {
    if name.is_empty()
        || name == "."
        || name == ".."
        || name.contains(['/', '\\', '\0'])
        || name.starts_with(MARKER)
        || name.starts_with(TMP_TAG)
    {
        bail!("\"{name}\" cannot be the name of an output file");
    }
    if name.len() > 255 {
        bail!(
            "the output file name {}… is longer than 255 bytes; shorten the scene's name or the surface's label",
            name.chars().take(40).collect::<String>()
        );
    }
    Ok(())
}

/// Whether `out` (an existing folder) can be swapped whole: SCAENA made it,
/// it holds no sub-folder, it is not the working folder, and it sits on
/// its parent's file system.
fn swappable(out: &Path, parent: &Path) -> bool {
    if !cfg!(target_os = "linux") || own_name(out).is_none() {
        return false;
    }
    if !fs::symlink_metadata(out.join(MARKER)).is_ok_and(|m| m.is_file()) && !earlier_outputs(out) {
        return false;
    }
    if let (Ok(a), Ok(b)) = (fs::canonicalize(out), std::env::current_dir())
        && b.starts_with(&a)
    {
        return false;
    }
    let same_fs = match (fs::metadata(out), fs::metadata(parent)) {
        (Ok(a), Ok(b)) => identity(&a).0 == identity(&b).0,
        _ => false,
    };
    let no_folders = fs::read_dir(out).is_ok_and(|d| {
        d.flatten()
            .all(|e| e.file_type().is_ok_and(|t| !t.is_dir()))
    });
    same_fs && no_folders
}

/// The extensions of SCAENA's outputs.
const EXTENSIONS: [&str; 7] = ["png", "npy", "csv", "json", "svg", "md", "html"];

fn output_like(name: &str) -> bool {
    !name.starts_with('.')
        && name
            .rsplit_once('.')
            .is_some_and(|(_, ext)| EXTENSIONS.contains(&ext))
}

/// Whether `dir` holds the outputs of an earlier SCAENA (which did not
/// mark its folders) and nothing else: regular files with the outputs'
/// extensions, a results JSON among them, and that version's temporaries.
fn earlier_outputs(dir: &Path) -> bool {
    let Ok(entries) = fs::read_dir(dir) else {
        return false;
    };
    let mut results = false;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if !e.file_type().is_ok_and(|t| t.is_file()) {
            return false;
        }
        if earlier_temporary(&name).is_some() {
            continue;
        }
        if !output_like(&name) {
            return false;
        }
        results |= name.ends_with("_results.json");
    }
    results
}

/// The process id in the name of an earlier SCAENA's temporary,
/// `.{output}.{pid}.tmp`.
fn earlier_temporary(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let (output, pid) = rest.rsplit_once('.')?;
    output_like(output).then(|| pid.parse().ok())?
}

/// Remove the temporaries an earlier SCAENA left in `dir` when it was
/// killed (regular files named `.{output}.{pid}.tmp` whose process is no
/// longer a running `scaena`).
fn remove_earlier_temporaries(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = earlier_temporary(&name) else {
            continue;
        };
        let running = fs::read_to_string(format!("/proc/{pid}/comm"))
            .map_or(!cfg!(target_os = "linux"), |c| c.trim() == "scaena");
        if !running && e.file_type().is_ok_and(|t| t.is_file()) {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// (device, inode) of a file.
fn identity(m: &fs::Metadata) -> (u64, u64) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        (m.dev(), m.ino())
    }
    #[cfg(not(unix))]
    {
        let _ = m;
        (0, 0)
    }
}

fn links(m: &fs::Metadata) -> u64 {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        m.nlink()
    }
    #[cfg(not(unix))]
    {
        let _ = m;
        1
    }
}

fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

/// 0o777 less the process's umask (read from /proc, so as not to change
/// it): the permissions `mkdir` gives.
fn default_dir_permissions() -> Option<fs::Permissions> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let umask = fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find_map(|l| l.strip_prefix("Umask:"))
                    .and_then(|v| u32::from_str_radix(v.trim(), 8).ok())
            })
            .unwrap_or(0o022);
        Some(fs::Permissions::from_mode(0o777 & !umask))
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// Exchange two folders in one step.
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{CWD, RenameFlags, renameat_with};
        renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(std::io::Error::from)
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (a, b);
        Err(std::io::Error::other("folders cannot be exchanged here"))
    }
}

/// Whether an error says the file system cannot do what was asked.
fn unsupported(e: &std::io::Error) -> bool {
    #[cfg(unix)]
    {
        use rustix::io::Errno;
        let codes = [Errno::INVAL, Errno::NOSYS, Errno::OPNOTSUPP].map(|c| c.raw_os_error());
        if e.raw_os_error().is_some_and(|c| codes.contains(&c)) {
            return true;
        }
    }
    e.kind() == std::io::ErrorKind::Unsupported
}

/// Rename `a` to `b`, which must not exist.
fn rename_new(a: &Path, b: &Path) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{CWD, RenameFlags, renameat_with};
        renameat_with(CWD, a, CWD, b, RenameFlags::NOREPLACE).map_err(std::io::Error::from)
    }
    #[cfg(not(target_os = "linux"))]
    {
        if fs::symlink_metadata(b).is_ok() {
            return Err(std::io::ErrorKind::AlreadyExists.into());
        }
        fs::rename(a, b)
    }
}

fn write_marker(dir: &Path, names: &BTreeSet<String>) -> std::io::Result<()> {
    let mut text = String::from(
        "# This folder is written by SCAENA (scaena render, scaena reproduce): each run\n\
         # replaces its files together. The files SCAENA wrote here:\n",
    );
    for n in names {
        text.push_str(n);
        text.push('\n');
    }
    let mut f = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(dir.join(MARKER))?;
    f.write_all(text.as_bytes())?;
    f.sync_all()
}

/// The names listed in `dir`'s marker (none if it has none).
fn read_marker(dir: &Path) -> BTreeSet<String> {
    super::read_regular(&dir.join(MARKER), 1 << 20)
        .ok()
        .map(|b| {
            String::from_utf8_lossy(&b)
                .lines()
                .filter(|l| !l.starts_with('#') && !l.is_empty())
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

/// Empty the old folder after a swap: its old versions of the new set's
/// files, the files carried into the new set (if still the same file),
/// the marker; then remove it. Anything else (a file that appeared during
/// the run) goes back into the output folder if its name is free. Whether
/// the folder is gone.
fn clear_old(
    old: &Path,
    out: &Path,
    names: &[String],
    carried: &[(std::ffi::OsString, (u64, u64))],
) -> bool {
    for n in names.iter().map(String::as_str).chain([MARKER]) {
        let p = old.join(n);
        if fs::symlink_metadata(&p).is_ok_and(|m| !m.is_dir()) {
            let _ = fs::remove_file(p);
        }
    }
    for (n, id) in carried {
        let p = old.join(n);
        if fs::symlink_metadata(&p).is_ok_and(|m| !m.is_dir() && identity(&m) == *id) {
            let _ = fs::remove_file(p);
        }
    }
    if fs::remove_dir(old).is_ok() {
        return true;
    }
    if let Ok(d) = fs::read_dir(old) {
        for e in d.flatten() {
            let _ = rename_new(&e.path(), &out.join(e.file_name()));
        }
    }
    fs::remove_dir(old).is_ok()
}

/// Remove the temporary folders named `prefix…` in `dir` that no running
/// SCAENA holds: left by runs that were killed.
fn remove_stale(dir: &Path, prefix: &str) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(prefix)) else {
            continue;
        };
        // Ours are exactly 12 random characters long, and folders.
        if rest.len() != 12 || !e.file_type().is_ok_and(|t| t.is_dir()) {
            continue;
        }
        let path = e.path();
        let Ok(f) = File::open(&path) else { continue };
        if cfg!(unix) && try_lock(&f) {
            clear_stale(&path);
        }
    }
}

/// Take the lock on an open temporary folder, without waiting: whether it
/// was free. (Released when the file closes, when the process ends too.)
fn try_lock(f: &File) -> bool {
    #[cfg(unix)]
    {
        use rustix::fs::{FlockOperation, flock};
        flock(f, FlockOperation::NonBlockingLockExclusive).is_ok()
    }
    #[cfg(not(unix))]
    {
        let _ = f;
        true
    }
}

/// Empty and remove a stale temporary folder, deleting only what SCAENA
/// wrote: with no marker, it is a set that never got into place (every
/// file in it SCAENA's); with one, it may be an old folder swapped out, of
/// which only the listed files, the marker and files linked elsewhere go.
fn clear_stale(dir: &Path) -> bool {
    let has_marker = fs::symlink_metadata(dir.join(MARKER)).is_ok_and(|m| m.is_file());
    let listed = read_marker(dir);
    let Ok(entries) = fs::read_dir(dir) else {
        return false;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let path = e.path();
        let Ok(meta) = fs::symlink_metadata(&path) else {
            continue;
        };
        if meta.is_dir() && name == OLD && !has_marker {
            clear_stale(&path);
            continue;
        }
        if !meta.is_file() {
            continue;
        }
        let ours = !has_marker || name == MARKER || listed.contains(&name) || links(&meta) > 1;
        if ours {
            let _ = fs::remove_file(&path);
        }
    }
    fs::remove_dir(dir).is_ok()
}

#[cfg(test)]
#[path = "../../tests/support/mod.rs"]
mod test_support;

#[cfg(test)]
mod tests;
