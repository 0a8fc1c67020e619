//! Atomic output sets: every file of a run is written to a temporary name beside its
//! destination and moved into place only when the whole set is written; a failure at any
//! point leaves every previous file as it was.
//!
//! **Targets** are checked when staged, before anything is replaced: an existing directory, a
//! path staged twice (after resolving `.`/`..` and symlinks: `-o x.json --report ./x.json`), a
//! file this run reads ([`begin_run`], [`note_input`]: `estimate-frf exp.csv -o exp.csv`) are
//! refused. A symlink given as a target is written *through*: its target file is replaced and
//! the link stays (a dangling link is refused).
//!
//! **Commit** first hard-links every file about to be replaced to a backup name, then renames
//! the staged files into place; should a rename fail midway (full disk, permissions changed
//! during the run), the files already moved are restored from their backups (or removed when
//! they were new) and the error names the file. Backups are removed after success.
//!
//! **Interrupted runs.** Temporary and backup names are `.NAME.frfkit-tmp-PID-SERIAL` and
//! `.NAME.frfkit-bak-PID-SERIAL`. Every live one is registered; [`abandon_outputs`] (called by
//! the CLI on SIGINT, SIGTERM and SIGHUP) removes them — it waits for a commit in progress,
//! and reports whether that commit put the set in place ([`committed`]). Before the first
//! rename a commit writes a journal `.frfkit-journal-PID-SERIAL` into every directory of the
//! set (each lists the whole set); it is removed once every file is in place. After SIGKILL or a
//! power loss the next run writing into one of those directories finds the journal of a dead
//! process and rolls the set back — every replaced file restored from its backup, every new one
//! removed — and then removes the leftovers of dead processes.
//!
//! **Concurrent runs.** A commit holds an advisory lock (`flock`) on every directory of the set
//! (the directory itself, so nothing is left behind), taken in sorted order: a second run
//! committing into the same directory waits until the first set is complete, so the files in
//! place are always one run's set.
//!
//! **Devices.** An existing target that is not a regular file (`/dev/null`, a character device,
//! a FIFO, `/dev/stdout`) is written directly at commit, never replaced. A path that ends in
//! `/` names a directory and is refused as a file output.

use crate::error::{Error, Result};
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

thread_local! {
    /// The files the current run read (canonical paths).
    static INPUTS: RefCell<BTreeSet<PathBuf>> = const { RefCell::new(BTreeSet::new()) };
}

/// Temporary and backup files that exist now, of every set in the process.
static LIVE: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());

/// Directories already cleaned of stale temporary files.
static CLEANED: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());

/// A commit of this process put its set in place (read by the interrupt handler).
static COMMITTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// A commit of this process is under way (from its locks to its clean-up).
static IN_COMMIT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether a commit is under way now: read by an interrupt handler *before* it waits in
/// [`abandon_outputs`], so that [`committed`] then tells whether that commit put its set in
/// place.
pub fn committing() -> bool {
    IN_COMMIT.load(std::sync::atomic::Ordering::SeqCst)
}

/// Whether the last commit of this process put its whole set in place.
pub fn committed() -> bool {
    COMMITTED.load(std::sync::atomic::Ordering::SeqCst)
}

/// Start a run on this thread: forget the inputs of the previous one.
pub fn begin_run() {
    INPUTS.with(|i| i.borrow_mut().clear());
}

/// Note that the current run reads `path` (an output may not replace it).
pub fn note_input(path: &Path) {
    if let Ok(p) = fs::canonicalize(path) {
        INPUTS.with(|i| i.borrow_mut().insert(p));
    }
}

/// Remove every temporary and backup file of the process (on an interrupt; the files in
/// place are untouched). Returns how many were removed.
pub fn abandon_outputs() -> usize {
    let mut live = LIVE.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let n = live.len();
    for p in live.iter() {
        let _ = fs::remove_file(p);
    }
    live.clear();
    n
}

#[doc(hidden)]
pub fn live() -> std::sync::MutexGuard<'static, BTreeSet<PathBuf>> {
    LIVE.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// `true` for the path `-` (standard input or output).
pub fn is_stdio(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// One staged file.
#[derive(Debug)]
#[doc(hidden)]
pub struct Staged {
    /// As the user gave it.
    path: PathBuf,
    /// Where it goes: canonical directory, symlinks resolved.
    dest: PathBuf,
    #[doc(hidden)]
    pub tmp: PathBuf,
}

/// Files staged for one run, moved into place together by [`OutputSet::commit`] (module
/// doc). Dropping an uncommitted set removes its temporary files.
#[derive(Debug, Default)]
pub struct OutputSet {
    #[doc(hidden)]
    pub staged: Vec<Staged>,
    stdout: Option<Vec<u8>>,
    /// Targets that are devices or FIFOs, written directly at commit: path and bytes.
    direct: Vec<(PathBuf, Vec<u8>)>,
}

/// A unique name beside `dest`: `.NAME.frfkit-KIND-PID-SERIAL`.
fn sibling(dest: &Path, kind: &str) -> PathBuf {
    static SERIAL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let serial = SERIAL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = dest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    dest.with_file_name(format!(".{name}.frfkit-{kind}-{}-{serial}", std::process::id()))
}

/// Remove temporary and backup files of dead processes from `dir` (once per directory and
/// process; only where `/proc` tells which processes live).
fn clean_stale(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    if !CLEANED.lock().unwrap_or_else(std::sync::PoisonError::into_inner).insert(dir.to_path_buf()) {
        return;
    }
    // a dead process's journal: roll its set back (under the directory's lock, taken only
    // then: a run that fails before its commit leaves the directory as it was)
    let dead_journals: Vec<PathBuf> = fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.strip_prefix(".frfkit-journal-")
                .and_then(|r| r.split('-').next())
                .and_then(|p| p.parse::<u32>().ok())
                .is_some_and(|pid| pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists())
        })
        .map(|e| e.path())
        .collect();
    if !dead_journals.is_empty() {
        let lock = lock_dir(dir).ok();
        for j in &dead_journals {
            roll_back(j);
        }
        drop(lock);
    }
    let Ok(entries) = fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.split(".frfkit-tmp-").nth(1).or_else(|| name.split(".frfkit-bak-").nth(1))
        else {
            continue;
        };
        if !name.starts_with('.') {
            continue;
        }
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else { continue };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// One entry of a commit's journal: where the file goes, its backup (`None`: it is new) and
/// the staged file.
#[derive(serde::Serialize, serde::Deserialize)]
struct JournalEntry {
    dest: PathBuf,
    backup: Option<PathBuf>,
    tmp: PathBuf,
}

/// Roll back the set of the journal at `path` (a process that died during its commit): every
/// replaced file back from its backup, every new file that was moved into place removed, the
/// staged files removed; then the journal. Idempotent (another directory's copy of the journal
/// may have done it already).
fn roll_back(path: &Path) {
    let Ok(text) = fs::read_to_string(path) else { return };
    // a journal cut short was written before any rename: nothing moved, only leftovers remain
    if let Ok(entries) = serde_json::from_str::<Vec<JournalEntry>>(&text) {
        for e in &entries {
            match &e.backup {
                Some(b) if fs::symlink_metadata(b).is_ok() => {
                    let _ = fs::rename(b, &e.dest);
                }
                Some(_) => {}
                // new: it was moved into place when its staged file is gone
                None if fs::symlink_metadata(&e.tmp).is_err() => {
                    let _ = fs::remove_file(&e.dest);
                }
                None => {}
            }
            let _ = fs::remove_file(&e.tmp);
        }
        // the other directories' copies of this journal are done with
        let name = path.file_name().unwrap_or_default();
        for e in &entries {
            if let Some(dir) = e.dest.parent() {
                let _ = fs::remove_file(dir.join(name));
            }
        }
    }
    let _ = fs::remove_file(path);
}

/// Take the advisory lock (`flock`) of the directory `dir` itself — no lock file is left
/// behind; waits while another process holds it.
fn lock_dir(dir: &Path) -> Result<File> {
    let f = File::open(dir).map_err(|e| Error::io(dir, "open the directory to lock it", &e))?;
    f.lock().map_err(|e| Error::io(dir, "lock", &e))?;
    Ok(f)
}

/// The test-only pause in a commit (`FRFKIT_TEST_COMMIT_PAUSE=K`): after `K` renames, create
/// `.frfkit-test-paused` in `dir` and wait (up to 60 s) for `.frfkit-test-resume` there, so
/// that a test can deliver a signal or start a second run at that point without timing.
fn test_pause(moved: usize, dir: &Path) {
    let Some(k) = std::env::var("FRFKIT_TEST_COMMIT_PAUSE").ok().and_then(|v| v.parse::<usize>().ok()) else {
        return;
    };
    if k != moved {
        return;
    }
    let _ = fs::write(dir.join(".frfkit-test-paused"), std::process::id().to_string());
    for _ in 0..6000 {
        if dir.join(".frfkit-test-resume").exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// Whether `path` exists and is neither a regular file nor a directory (a device, a FIFO, a
/// socket: written directly, never replaced).
fn is_special(path: &Path) -> bool {
    fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Where a file written to `path` goes: the canonical directory and the name, the target of
/// a symlink (written through).
fn destination(path: &Path) -> Result<PathBuf> {
    let p = path.display();
    if path.as_os_str().as_encoded_bytes().ends_with(b"/") {
        return Err(Error::usage(format!("{p}: ends in '/', a directory name, not a file name")));
    }
    let meta = fs::symlink_metadata(path);
    let resolved = match &meta {
        Ok(m) if m.file_type().is_symlink() => fs::canonicalize(path).map_err(|_| {
            Error::data(format!("{p}: a symlink to a file that does not exist: give the output another name"))
        })?,
        _ => path.to_path_buf(),
    };
    if resolved.is_dir() {
        return Err(Error::usage(format!("{p}: is a directory, not a file name")));
    }
    let name = resolved
        .file_name()
        .filter(|n| *n != ".." && *n != ".")
        .ok_or_else(|| Error::usage(format!("{p}: not a file name")))?
        .to_os_string();
    let dir = resolved.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create directory", &e))?;
    let dir = fs::canonicalize(dir).map_err(|e| Error::io(dir, "resolve", &e))?;
    Ok(dir.join(name))
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Write `path` through `fill` into a temporary file beside its destination (module doc:
    /// the target checks). Parent directories are created.
    ///
    /// # Errors
    /// A target that is a directory, not a file name, a dangling symlink, already staged
    /// (after resolving the path) or an input of this run; a directory that cannot be created;
    /// an error of `fill` or of the file system.
    pub fn write(
        &mut self,
        path: &Path,
        fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<()> {
        if is_stdio(path) {
            if self.stdout.is_some() {
                return Err(Error::usage("the run would write standard output twice"));
            }
            let mut buf = Vec::new();
            fill(&mut buf).map_err(|e| Error::io(Path::new("<stdout>"), "write", &e))?;
            self.stdout = Some(buf);
            return Ok(());
        }
        if !path.as_os_str().as_encoded_bytes().ends_with(b"/") && is_special(path) {
            let mut buf = Vec::new();
            fill(&mut buf).map_err(|e| Error::io(path, "write", &e))?;
            self.direct.push((path.to_path_buf(), buf));
            return Ok(());
        }
        let dest = destination(path)?;
        if let Some(s) = self.staged.iter().find(|s| s.dest == dest) {
            let also = if s.path == path { String::new() } else { format!(" (as {})", s.path.display()) };
            return Err(Error::usage(format!(
                "{}: the run would write this file twice{also}",
                path.display()
            )));
        }
        if INPUTS.with(|i| i.borrow().contains(&dest)) {
            return Err(Error::usage(format!(
                "{}: is also an input of this run: write the output to another file",
                path.display()
            )));
        }
        if let Some(dir) = dest.parent() {
            clean_stale(dir);
        }
        let tmp = sibling(&dest, "tmp");
        live().insert(tmp.clone());
        let result = (|| {
            let file = File::create(&tmp)?;
            let mut w = BufWriter::with_capacity(1 << 16, file);
            fill(&mut w)?;
            let file = w.into_inner().map_err(|e| e.into_error())?;
            file.sync_all()
        })();
        if let Err(e) = result {
            let _ = fs::remove_file(&tmp);
            live().remove(&tmp);
            return Err(Error::io(path, "write", &e));
        }
        self.staged.push(Staged { path: path.to_path_buf(), dest, tmp });
        Ok(())
    }

    /// Write a whole byte buffer.
    ///
    /// # Errors
    /// As [`OutputSet::write`].
    pub fn write_bytes(&mut self, path: &Path, bytes: &[u8]) -> Result<()> {
        self.write(path, |w| w.write_all(bytes))
    }

    /// Paths staged so far, in order (`-` last when standard output is written).
    pub fn paths(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = self.staged.iter().map(|s| s.path.clone()).collect();
        out.extend(self.direct.iter().map(|d| d.0.clone()));
        if self.stdout.is_some() {
            out.push(PathBuf::from("-"));
        }
        out
    }

    /// Move every staged file into place, all or nothing (module doc); then write standard
    /// output. Returns the paths as given.
    ///
    /// # Errors
    /// A backup or rename that fails (the error names the file; every previous file is then
    /// as before), or standard output that cannot be written (closed, a broken pipe).
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        let staged = std::mem::take(&mut self.staged);
        // standard output first checked open: a closed descriptor is an error, not silence
        let stdout = match self.stdout.take() {
            Some(bytes) => Some((open_stdout()?, bytes)),
            None => None,
        };
        // the directories of the set, locked in sorted order (no deadlock between two runs);
        // waiting for another run's commit can still be interrupted
        let dirs: BTreeSet<PathBuf> =
            staged.iter().filter_map(|s| s.dest.parent().map(Path::to_path_buf)).collect();
        let locks = dirs.iter().map(|d| lock_dir(d)).collect::<Result<Vec<File>>>()?;
        let mut guard = live(); // an interrupt waits until the set is in place or restored
        COMMITTED.store(false, std::sync::atomic::Ordering::SeqCst);
        IN_COMMIT.store(true, std::sync::atomic::Ordering::SeqCst);
        let mut backups: Vec<Option<PathBuf>> = Vec::with_capacity(staged.len());
        let mut failure = None;
        for s in &staged {
            if failure.is_some() {
                break;
            }
            if fs::symlink_metadata(&s.dest).is_ok() {
                let bak = sibling(&s.dest, "bak");
                guard.insert(bak.clone());
                match fs::hard_link(&s.dest, &bak).or_else(|_| fs::copy(&s.dest, &bak).map(|_| ())) {
                    Ok(()) => backups.push(Some(bak)),
                    Err(e) => failure = Some(Error::io(&s.path, "back up", &e)),
                }
            } else {
                backups.push(None);
            }
        }
        // the journal, in every directory of the set, before the first rename
        let mut journals = Vec::new();
        if failure.is_none() && !staged.is_empty() {
            let entries: Vec<JournalEntry> = staged
                .iter()
                .zip(&backups)
                .map(|(s, b)| JournalEntry { dest: s.dest.clone(), backup: b.clone(), tmp: s.tmp.clone() })
                .collect();
            let text = serde_json::to_string(&entries).unwrap_or_default();
            let name = sibling(Path::new("x"), "journal");
            let name =
                name.file_name().unwrap_or_default().to_string_lossy().replacen(".x.frfkit-", ".frfkit-", 1);
            for d in &dirs {
                let j = d.join(&name);
                let written = File::create(&j).and_then(|mut f| {
                    f.write_all(text.as_bytes())?;
                    f.sync_all()
                });
                journals.push(j.clone());
                if let Err(e) = written {
                    failure = Some(Error::io(&j, "write the commit journal", &e));
                    break;
                }
            }
        }
        let mut moved = 0;
        if failure.is_none() {
            for s in &staged {
                if let Err(e) = fs::rename(&s.tmp, &s.dest) {
                    failure = Some(Error::io(&s.path, "move into place", &e));
                    break;
                }
                moved += 1;
                if let Some(d) = s.dest.parent() {
                    test_pause(moved, d);
                }
            }
        }
        if failure.is_some() {
            for (s, bak) in staged.iter().zip(&backups).take(moved) {
                let _ = match bak {
                    Some(b) => fs::rename(b, &s.dest),
                    None => fs::remove_file(&s.dest),
                };
            }
        }
        // the set is in place (or restored): the journals go first, then the backups
        for j in &journals {
            let _ = fs::remove_file(j);
        }
        for s in &staged {
            let _ = fs::remove_file(&s.tmp);
            guard.remove(&s.tmp);
        }
        for b in backups.iter().flatten() {
            let _ = fs::remove_file(b);
            guard.remove(b);
        }
        drop(locks);
        if failure.is_none() {
            COMMITTED.store(true, std::sync::atomic::Ordering::SeqCst);
        }
        IN_COMMIT.store(false, std::sync::atomic::Ordering::SeqCst);
        drop(guard);
        if let Some(e) = failure {
            return Err(e);
        }
        let mut done: Vec<PathBuf> = staged.into_iter().map(|s| s.path).collect();
        for (path, bytes) in std::mem::take(&mut self.direct) {
            fs::OpenOptions::new()
                .write(true)
                .open(&path)
                .and_then(|mut f| f.write_all(&bytes).and_then(|()| f.flush()))
                .map_err(|e| Error::io(&path, "write", &e))?;
            done.push(path);
        }
        if let Some((mut out, bytes)) = stdout {
            out.write_all(&bytes)
                .and_then(|()| out.flush())
                .map_err(|e| Error::io(Path::new("<stdout>"), "write", &e))?;
            done.push(PathBuf::from("-"));
        }
        Ok(done)
    }
}

/// Standard output as a file of its own descriptor (a duplicate): fails when it is closed,
/// where Rust's `stdout()` would silently drop what is written.
fn open_stdout() -> Result<File> {
    use std::os::fd::AsFd;
    if stdout_was_closed() {
        return Err(Error::io(
            Path::new("<stdout>"),
            "write",
            &std::io::Error::other("standard output is closed"),
        ));
    }
    let fd = std::io::stdout()
        .as_fd()
        .try_clone_to_owned()
        .map_err(|e| Error::io(Path::new("<stdout>"), "write", &e))?;
    Ok(File::from(fd))
}

/// Whether standard output was closed when the process started: Rust's runtime then opens
/// `/dev/null` read-write in its place (a shell's `> /dev/null` opens it write-only), so
/// that is taken as closed (Linux: `/proc/self/fd/1` and its flags; elsewhere `false`).
fn stdout_was_closed() -> bool {
    let Ok(link) = fs::read_link("/proc/self/fd/1") else { return false };
    if link != Path::new("/dev/null") {
        return false;
    }
    let Ok(info) = fs::read_to_string("/proc/self/fdinfo/1") else { return false };
    info.lines()
        .find_map(|l| l.strip_prefix("flags:"))
        .and_then(|f| u32::from_str_radix(f.trim(), 8).ok())
        .is_some_and(|f| f & 0o3 == 0o2)
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        let mut guard = live();
        for s in &self.staged {
            let _ = fs::remove_file(&s.tmp);
            guard.remove(&s.tmp);
        }
    }
}
