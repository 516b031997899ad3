//! Where the library's progress lines, notes and warnings go. Long jobs (`results collect`) say
//! what they are doing as they go; the library hands each line to a [`Log`] and the caller
//! decides where it ends up (`sasavan-train` writes it to stderr, tests keep it in memory), so no
//! library module prints by itself.

use std::sync::Mutex;

/// A sink for progress lines.
pub trait Log: Send + Sync {
    /// One line (no trailing newline): progress, or a note or warning that starts with `note:` /
    /// `warning:` / `skipped:`.
    fn line(&self, text: &str);
}

/// Keeps the lines (tests; or a caller that shows them later).
#[derive(Debug, Default)]
pub struct MemoryLog {
    lines: Mutex<Vec<String>>,
}

impl MemoryLog {
    /// The lines so far, in order.
    pub fn lines(&self) -> Vec<String> {
        self.lines.lock().map(|l| l.clone()).unwrap_or_default()
    }
}

impl Log for MemoryLog {
    fn line(&self, text: &str) {
        if let Ok(mut lines) = self.lines.lock() {
            lines.push(text.to_string());
        }
    }
}
