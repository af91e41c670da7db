//! Where t2grid finds the files it ships - `params/` (systems, scenarios, controllers, grid
//! codes) and `data/` (the IEEE 34-bus feeder) - so that the binary works from any directory.
//! The first of these that holds `params/scenarios` is the share root:
//! 1. `T2GRID_SHARE`, when set (an explicit choice; an error when it holds no `params/`);
//! 2. the current directory (a checkout of t2grid, or a lab's own tree laid out alike);
//! 3. `share/t2grid` under each `AMENT_PREFIX_PATH` entry (a colcon install space);
//! 4. the source tree the binary was built from (`cargo install --path .`, `cargo run`).
//!
//! A relative path inside a parameter or scenario file (`params/controllers/ch4_pi.yaml`,
//! `data/ieee34/...`) names a file under the share root unless it exists from the current
//! directory; a path a user gives on the command line is taken as it is.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use thiserror::Error;

/// No share root was found.
#[derive(Debug, Clone, Error)]
#[error("no t2grid share directory (one with params/scenarios): looked in {looked}")]
pub struct ShareError {
    /// Where it looked, in order.
    pub looked: String,
}

fn holds_params(dir: &Path) -> bool {
    dir.join("params/scenarios").is_dir()
}

/// The candidates in order, each with how it was found.
fn candidates() -> Vec<(PathBuf, String)> {
    let mut c = Vec::new();
    if let Some(dir) = std::env::var_os("T2GRID_SHARE") {
        c.push((PathBuf::from(&dir), format!("T2GRID_SHARE={}", Path::new(&dir).display())));
        // An explicit choice stands alone.
        return c;
    }
    c.push((PathBuf::from("."), "the current directory".into()));
    if let Some(prefixes) = std::env::var_os("AMENT_PREFIX_PATH") {
        for p in std::env::split_paths(&prefixes) {
            let dir = p.join("share/t2grid");
            let how = format!("{} (AMENT_PREFIX_PATH)", dir.display());
            c.push((dir, how));
        }
    }
    let source = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let how = format!("{} (the source tree this binary was built from)", source.display());
    c.push((source, how));
    c
}

fn find() -> Result<PathBuf, ShareError> {
    let c = candidates();
    c.iter()
        .find(|(dir, _)| holds_params(dir))
        .map(|(dir, _)| dir.clone())
        .ok_or_else(|| ShareError { looked: c.into_iter().map(|(_, how)| how).collect::<Vec<_>>().join(", ") })
}

/// The share root, found once per process.
pub fn root() -> Result<&'static Path, ShareError> {
    static ROOT: OnceLock<Result<PathBuf, ShareError>> = OnceLock::new();
    ROOT.get_or_init(find).as_ref().map(PathBuf::as_path).map_err(Clone::clone)
}

/// A path from a parameter or scenario file: as it is when absolute or when it exists from the
/// current directory, otherwise under the share root (if there is one).
pub fn resolve(path: &Path) -> PathBuf {
    if path.is_absolute() || path.exists() {
        return path.to_path_buf();
    }
    match root() {
        Ok(root) => root.join(path),
        Err(_) => path.to_path_buf(),
    }
}
