//! Replacing an earlier run's output file without freeing its blocks while a run goes on.

use std::fs::File;
use std::path::{Path, PathBuf};

/// Files moved aside or left aside by [`create_replacing`]: removed by [`Replaced::remove`] or
/// when dropped (the recorder's end), after the run.
pub(crate) struct Replaced(Vec<PathBuf>);

impl Replaced {
    pub(crate) fn none() -> Self {
        Self(Vec::new())
    }

    pub(crate) fn remove(&mut self) {
        for p in self.0.drain(..) {
            if let Err(e) = std::fs::remove_file(&p) {
                tracing::debug!("cannot remove {}: {e}", p.display());
            }
        }
    }
}

impl Drop for Replaced {
    fn drop(&mut self) {
        self.remove();
    }
}

/// Creates `path` empty for a run that has already started. An earlier run's file there is
/// renamed to a hidden sibling of this process (`.NAME.previous-<pid>`) and removed after the
/// run, instead of truncated: freeing a long run's blocks takes milliseconds (4.7–10.8 ms for
/// 100,000 rows on this project's VMs), which the caller — the controller, making its files at
/// the plant's first state — would spend inside the first step. Such siblings that a killed run
/// left are removed after the run too, not renamed over (that would free their blocks now). A
/// symbolic link, or a failed rename, is truncated as before; if the create fails, the earlier
/// file is put back.
pub(crate) fn create_replacing(path: &Path) -> std::io::Result<(File, Replaced)> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let prefix = format!(".{name}.previous-");
    let aside = path.with_file_name(format!("{prefix}{}", std::process::id()));
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut replaced = Replaced::none();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&prefix)
                && e.file_type().is_ok_and(|t| t.is_file())
            {
                replaced.0.push(e.path());
            }
        }
    }
    let moved = matches!(std::fs::symlink_metadata(path), Ok(m) if m.is_file())
        && !replaced.0.contains(&aside)
        && std::fs::rename(path, &aside).is_ok();
    if moved {
        replaced.0.push(aside.clone());
    }
    match File::create(path) {
        Ok(file) => Ok((file, replaced)),
        Err(e) => {
            if moved {
                // the earlier run's file back where it was: this run writes nothing
                replaced.0.retain(|p| p != &aside);
                let _ = std::fs::rename(&aside, path);
            }
            Err(e)
        }
    }
}
