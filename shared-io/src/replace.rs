//! Replacing an earlier run's output file without freeing its blocks while a run starts.

use std::fs::File;
use std::path::{Path, PathBuf};

/// An earlier run's file moved aside by [`create_replacing`]; removed by [`Replaced::remove`]
/// or when dropped (the recorder's end), after the run.
pub(crate) struct Replaced(pub(crate) Option<PathBuf>);

impl Replaced {
    pub(crate) fn remove(&mut self) {
        if let Some(p) = self.0.take() {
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

/// Creates `path` empty for this run. An earlier run's file there is first renamed to a hidden
/// sibling (`.NAME.previous`) and removed after the run, instead of truncated here: freeing a
/// long run's blocks takes milliseconds (5–10 ms for 100,000 rows on this project's VMs), and
/// the controller, which learns the run's length from the plant's first state, creates its
/// files there (trajectory.csv, the MCAP log), so the first step waited for it. If the rename fails, the file is truncated as
/// before; a sibling left by a run that crashed is renamed over.
pub(crate) fn create_replacing(path: &Path) -> std::io::Result<(File, Replaced)> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let aside = path.with_file_name(format!(".{name}.previous"));
    let replaced = match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_file() && std::fs::rename(path, &aside).is_ok() => Replaced(Some(aside)),
        _ => Replaced(None),
    };
    match File::create(path) {
        Ok(file) => Ok((file, replaced)),
        Err(e) => {
            // the earlier run's file back where it was: this run writes nothing
            let mut replaced = replaced;
            if let Some(aside) = replaced.0.take() {
                let _ = std::fs::rename(&aside, path);
            }
            Err(e)
        }
    }
}
