//! Pins `sasavan-train`'s behaviour when its reader goes away (`sasavan-train eval … | head -1`):
//! no panic, a clean exit, and the report file is still written, whole.

use std::path::Path;
use std::process::{Command, Stdio};

#[test]
fn a_closed_stdout_neither_panics_nor_stops_the_eval_report() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = std::env::temp_dir().join(format!("sasavan-train-closed-stdout-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let report = dir.join("report.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sasavan-train"))
        .current_dir(&root)
        .args(["eval", "--model", "crate/web/tests/fixtures/tiny_av_nav.onnx", "--split", "val", "--limit", "2"])
        .arg("--out")
        .arg(&report)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs sasavan-train");
    // Close the read end before the first line is printed.
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("waits");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let parsed: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report).expect("the report was written")).expect("whole JSON");
    assert_eq!(parsed["episodes"], 2, "{parsed}");
    let names: Vec<_> = std::fs::read_dir(&dir).expect("list").map(|e| e.expect("entry").file_name()).collect();
    assert_eq!(names.len(), 1, "temporary files left behind: {names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
