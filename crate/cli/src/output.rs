//! What the CLI writes: lines on stdout and stderr that never panic, and output files written
//! atomically.
//!
//! `println!` panics when stdout is closed (`sasavan rir … | head -1`), which aborted the command
//! before it wrote its files. [`say!`] and [`warn!`] stop printing instead and let the work finish.
//! Every output file goes through [`write_atomic`], so a reader never sees half a file and a
//! failed run leaves the old one in place.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);
static STDERR_CLOSED: AtomicBool = AtomicBool::new(false);

/// `println!` that does not panic: once stdout fails (a closed pipe, a full disk) the rest of the
/// output is dropped and the command carries on.
macro_rules! say {
    () => {
        $crate::output::line(false, format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::output::line(false, format_args!($($arg)*))
    };
}

/// `eprintln!` that does not panic, as [`say!`] for stderr.
macro_rules! warn {
    ($($arg:tt)*) => {
        $crate::output::line(true, format_args!($($arg)*))
    };
}

/// Writes one line to stdout (or stderr); after the first failure that stream stays silent. A
/// failure other than a closed pipe is reported once on stderr.
pub fn line(to_stderr: bool, args: std::fmt::Arguments) {
    let closed = if to_stderr { &STDERR_CLOSED } else { &STDOUT_CLOSED };
    if closed.load(Ordering::Relaxed) {
        return;
    }
    let written = if to_stderr {
        let mut err = std::io::stderr().lock();
        err.write_fmt(args).and_then(|()| err.write_all(b"\n"))
    } else {
        let mut out = std::io::stdout().lock();
        out.write_fmt(args).and_then(|()| out.write_all(b"\n")).and_then(|()| out.flush())
    };
    if let Err(e) = written {
        closed.store(true, Ordering::Relaxed);
        if !to_stderr && e.kind() != std::io::ErrorKind::BrokenPipe {
            let _ = writeln!(std::io::stderr(), "warning: stdout: {e}; further output is dropped");
        }
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder (so the rename
/// cannot cross file systems), synced, then renamed over `path`. Creates missing parent folders;
/// on failure the temporary file is removed and `path` is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = path.file_name().with_context(|| format!("{} is not a file path", path.display()))?;
    let tmp = dir.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
    let written = (|| -> std::io::Result<()> {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    let renamed = written.with_context(|| format!("writing {}", tmp.display())).and_then(|()| {
        std::fs::rename(&tmp, path).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
    });
    if renamed.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    renamed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_atomic_replaces_the_file_and_leaves_no_temporary_behind() {
        let dir = std::env::temp_dir().join(format!("sasavan-write-atomic-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("sub").join("out.json.gz");
        write_atomic(&path, b"first").expect("creates the folder and the file");
        write_atomic(&path, b"second").expect("replaces it");
        assert_eq!(std::fs::read(&path).expect("read"), b"second");
        let names: Vec<_> =
            std::fs::read_dir(dir.join("sub")).expect("list").map(|e| e.expect("entry").file_name()).collect();
        assert_eq!(names, ["out.json.gz"]);
        // A path whose parent is a file fails cleanly and leaves the file alone.
        assert!(write_atomic(&path.join("x.png"), b"no").is_err());
        assert_eq!(std::fs::read(&path).expect("read"), b"second");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
