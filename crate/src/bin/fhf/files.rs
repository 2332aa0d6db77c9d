//! Reading inputs and writing outputs safely: every output is written to a temporary file beside
//! it and renamed into place (a killed or failed run leaves the old file or the whole new one,
//! never half of it), and an output that is also an input (or another output) is refused before
//! anything runs.

use std::io::Write as _;
use std::path::{Path, PathBuf};

pub type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

pub fn read(path: &Path) -> AnyResult<String> {
    std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()).into())
}

pub fn read_bytes(path: &Path) -> AnyResult<Vec<u8>> {
    std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()).into())
}

/// Writes `bytes` to `path` atomically: a hidden temporary file in the same directory (same file
/// system, so the rename is atomic), flushed to disk, then renamed over `path`. On an error the
/// temporary file is removed; after a SIGKILL it may remain (named `.NAME.fhf-tmp-PID`), but `path`
/// is never half-written.
pub fn write(path: &Path, bytes: &[u8]) -> AnyResult<()> {
    let name = path.file_name().ok_or_else(|| format!("cannot write {}: not a file name", path.display()))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let tmp = dir.join(format!(".{}.fhf-tmp-{}", name.to_string_lossy(), std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write {}: {e}", path.display()).into()
    })
}

/// One path as the file system sees it: canonical when it exists, else its parent's canonical
/// form joined with the name (so `./a.json` and `a.json` compare equal before either exists).
fn identity(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let parent = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (parent.canonicalize(), path.file_name()) {
        (Ok(d), Some(n)) => d.join(n),
        _ => path.to_path_buf(),
    }
}

/// Refuses outputs that would overwrite an input or each other (`fit --joints a --out a`,
/// `synth --out x --truth x`), before any work is done.
pub fn distinct(inputs: &[&Path], outputs: &[&Path]) -> AnyResult<()> {
    let ins: Vec<PathBuf> = inputs.iter().map(|p| identity(p)).collect();
    let mut seen: Vec<PathBuf> = Vec::new();
    for out in outputs {
        let id = identity(out);
        if ins.contains(&id) {
            return Err(format!("refusing to overwrite the input {} with an output: give another --out", out.display()).into());
        }
        if seen.contains(&id) {
            return Err(format!("two outputs are the same file, {}: give each its own path", out.display()).into());
        }
        seen.push(id);
    }
    Ok(())
}
