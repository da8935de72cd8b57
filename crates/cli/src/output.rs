//! All-or-nothing output: files are written into a hidden staging folder inside `--out`, and
//! moved into place only when every run and every file has succeeded. On any failure the staging
//! folder is removed, so `--out` never holds a half-written result; on SIGINT or SIGTERM too
//! ([`on_signals`]), and a staging folder a killed run left (SIGKILL, a crash) is removed by the
//! next run into the same `--out`.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result};

/// The staging folders of this process not yet committed or removed, each with its `--out` if
/// this process created it (removed too when it holds nothing else).
static LIVE: Mutex<Vec<(PathBuf, Option<PathBuf>)>> = Mutex::new(Vec::new());

/// A command that stops on its own when asked (a sweep keeps what it finished): set on the
/// first signal instead of exiting.
static GRACEFUL: Mutex<Option<Arc<AtomicBool>>> = Mutex::new(None);

/// Installs the process's SIGINT and SIGTERM handler (once, in `main`): the first signal stops
/// a graceful command ([`stop_on_signal`]); otherwise, or on a second signal, every live staging
/// folder is removed and the process exits with 130.
pub fn on_signals() {
    let _ = ctrlc::set_handler(|| {
        let graceful = GRACEFUL.lock().ok().and_then(|mut g| g.take());
        if let Some(stop) = graceful {
            stop.store(true, Ordering::SeqCst);
            return;
        }
        if let Ok(live) = LIVE.lock() {
            for (dir, created) in live.iter() {
                let _ = fs::remove_dir_all(dir);
                if let Some(out) = created {
                    let _ = fs::remove_dir(out);
                }
            }
        }
        eprintln!("stopped by a signal; nothing was written");
        std::process::exit(130);
    });
}

/// Lets the first SIGINT or SIGTERM set `stop` instead of ending the process.
pub fn stop_on_signal(stop: Arc<AtomicBool>) {
    if let Ok(mut g) = GRACEFUL.lock() {
        *g = Some(stop);
    }
}

/// Removes the staging folders in `out` whose process is gone (Linux: no `/proc/PID`).
fn remove_stale(out: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(out) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let pid = name
            .to_str()
            .and_then(|n| n.strip_prefix(".usde-staging-"))
            .and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid {
            if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                let _ = fs::remove_dir_all(e.path());
            }
        }
    }
}

fn forget(dir: &Path) {
    if let Ok(mut live) = LIVE.lock() {
        live.retain(|(d, _)| d != dir);
    }
}

/// A staging folder for one invocation.
pub struct Staging {
    out: PathBuf,
    dir: PathBuf,
    files: Vec<PathBuf>,
    committed: bool,
    /// Whether `out` was created by this invocation (then a failure removes it too).
    created_out: bool,
}

impl Staging {
    /// Creates `out` (if needed) and a fresh staging folder inside it, so that an unwritable
    /// `--out` fails before any simulation runs.
    pub fn create(out: &Path) -> Result<Self> {
        let created_out = !out.exists();
        fs::create_dir_all(out)
            .with_context(|| format!("--out {}: cannot create the folder", out.display()))?;
        remove_stale(out);
        let dir = out.join(format!(".usde-staging-{}", std::process::id()));
        fs::create_dir_all(&dir)
            .with_context(|| format!("--out {}: folder is not writable", out.display()))?;
        if let Ok(mut live) = LIVE.lock() {
            live.push((dir.clone(), created_out.then(|| out.to_path_buf())));
        }
        Ok(Self {
            out: out.to_path_buf(),
            dir,
            files: Vec::new(),
            committed: false,
            created_out,
        })
    }

    /// The staging path of `relative`, with its parent folders created; remembered for commit.
    pub fn path(&mut self, relative: &str) -> Result<PathBuf> {
        let path = self.dir.join(relative);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent)
                .with_context(|| format!("cannot create {}", parent.display()))?;
        }
        self.files.push(PathBuf::from(relative));
        Ok(path)
    }

    /// Writes `relative` with `write`.
    pub fn write_with(
        &mut self,
        relative: &str,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<()> {
        let path = self.path(relative)?;
        write_file(&path, write)
    }

    /// Moves every staged file into `--out`; returns how many. Every destination is checked
    /// first (a folder where a file goes, a file where a folder goes), so that a clash moves
    /// nothing.
    /// The files staged so far, relative to the output folder, in the order they were asked for.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    pub fn commit(mut self) -> Result<usize> {
        for rel in &self.files {
            let to = self.out.join(rel);
            if to.is_dir() {
                anyhow::bail!(
                    "--out {}: {} is a folder; nothing was written",
                    self.out.display(),
                    to.display()
                );
            }
            let mut parent = to.parent();
            while let Some(p) = parent {
                if p == self.out {
                    break;
                }
                if p.exists() && !p.is_dir() {
                    anyhow::bail!(
                        "--out {}: {} is a file, not a folder; nothing was written",
                        self.out.display(),
                        p.display()
                    );
                }
                parent = p.parent();
            }
        }
        for rel in &self.files {
            let (from, to) = (self.dir.join(rel), self.out.join(rel));
            if let Some(parent) = to.parent() {
                fs::create_dir_all(parent)
                    .with_context(|| format!("cannot create {}", parent.display()))?;
            }
            fs::rename(&from, &to).with_context(|| format!("cannot move {}", to.display()))?;
        }
        self.committed = true;
        let _ = fs::remove_dir_all(&self.dir);
        forget(&self.dir);
        Ok(self.files.len())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.dir);
            forget(&self.dir);
            if self.created_out {
                // Only our staging folder was in it: leave no empty --out behind.
                let _ = fs::remove_dir(&self.out);
            }
        }
    }
}

/// Writes `path` through a buffer with `write`, naming the file on failure.
pub fn write_file(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let file =
        fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut w = BufWriter::new(file);
    write(&mut w).with_context(|| format!("cannot write {}", path.display()))?;
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}
