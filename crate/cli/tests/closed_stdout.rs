//! Pins the CLI's behaviour when its reader goes away (`sasavan rir … | head -1`): no panic, a
//! clean exit, and the output files are still written, whole.

use std::process::{Command, Stdio};

#[test]
fn a_closed_stdout_neither_panics_nor_stops_the_output_files() {
    let dir = std::env::temp_dir().join(format!("sasavan-closed-stdout-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (png, wav) = (dir.join("rir.png"), dir.join("rir.wav"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_sasavan"))
        .args(["rir", "--source", "1,1.5,1", "--node", "3", "-o"])
        .arg(&png)
        .arg("--wav")
        .arg(&wav)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs sasavan");
    // Close the read end before the first line is printed.
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("waits");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let png_bytes = std::fs::read(&png).expect("the PNG was written");
    assert!(png_bytes.starts_with(b"\x89PNG"));
    let wav_bytes = std::fs::read(&wav).expect("the WAV was written");
    assert!(wav_bytes.starts_with(b"RIFF") && wav_bytes.len() > 44);
    let names: Vec<_> = std::fs::read_dir(&dir).expect("list").map(|e| e.expect("entry").file_name()).collect();
    assert_eq!(names.len(), 2, "temporary files left behind: {names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
