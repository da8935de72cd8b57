//! All-or-nothing output: files are written into a hidden staging folder inside `--out`, and
//! moved into place only when every run and every file has succeeded. On any failure the staging
//! folder is removed, so `--out` never holds a half-written result.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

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
        let dir = out.join(format!(".usde-staging-{}", std::process::id()));
        fs::create_dir_all(&dir)
            .with_context(|| format!("--out {}: folder is not writable", out.display()))?;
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
        Ok(self.files.len())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.dir);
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
