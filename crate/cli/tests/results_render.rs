//! `sasavan results render`: the doc's tables from a fixture, errors that name the file and
//! field, `--check` catching drift, and the committed docs/RESULTS.md matching its JSON.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/results")
}

/// A fresh, empty temporary folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sasavan-results-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn render(results: &Path, out: &Path, check: bool) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sasavan"));
    cmd.current_dir(workspace()).args(["results", "render", "--results"]).arg(results);
    cmd.arg("--doc").arg(out.join("RESULTS.md")).arg("--figures").arg(out.join("figures"));
    if check {
        cmd.arg("--check");
    }
    cmd.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn the_fixture_renders_the_papers_table_rows() {
    let out = temp_dir("rows");
    let o = render(&fixture(), &out, false);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = std::fs::read_to_string(out.join("RESULTS.md")).unwrap();
    for expected in [
        // Three seeds each: mean ± sample sd [min–max].
        "| AV-Nav (ours, n = 3 seeds) | 0.600 ± 0.000 [0.600–0.600] | 0.450 ± 0.000 [0.450–0.450] | 0.300 ± 0.000 \
         [0.300–0.300] | 0.400 ± 0.100 [0.300–0.500] | 0.200 ± 0.050 [0.150–0.250] | 0.100 ± 0.025 [0.075–0.125] |",
        "| SA²+AV-Nav (ours, n = 3 seeds) | 0.600 ± 0.000 [0.600–0.600] | 0.500 ± 0.000 [0.500–0.500] | 0.300 ± 0.000 \
         [0.300–0.300] | 0.800 ± 0.100 [0.700–0.900] | 0.600 ± 0.100 [0.500–0.700] | 0.300 ± 0.050 [0.250–0.350] |",
        "| SA² − AV-Nav (ours, difference of the means) | 0.000 | +0.050 | 0.000 | +0.400 | +0.400 | +0.200 |",
        "| Random (oracle stop) | 0.100 | 0.020 | 0.010 | 0.100 | 0.020 | 0.010 |",
        "| Oracle (shortest path) | 1.000 | 1.000 | 1.000 | 1.000 | 1.000 | 1.000 |",
        "| *SA²+AV-Nav, paper (Replica)* | 0.898 | 0.689 | 0.400 | 0.823 | 0.606 | 0.330 |",
        // The per-seed table.
        "| `av_nav_cpu_union_seed2` | AV-Nav | 2 | embedded | 0.600 | 0.450 | 0.300 | 0.300 | 0.150 | 0.075 |",
        // Table II: the ablation beside the main runs of its seed, the missing one "not run".
        "| AV-Nav w/o AC (location predictor only) | 0 | 0.650 | 0.400 | 0.200 | 0.450 | 0.300 | 0.200 | 0.749 / 0.584 / \
         0.292 |",
        "| AV-Nav w/o LP (classifier only) | 0 | not run | — | — | not run | — | — | 0.766 / 0.588 / 0.266 |",
        "| AV-Nav, all seeds (for scale) | 3 seeds | 0.400 ± 0.100 [0.300–0.500] |",
        // The runs table: selected update, budget cost; the pending run; the shipped model.
        "| `av_nav_cpu_union` | apartment | AV-Nav | 0 | both banks | 200 (240,000) | 0.050 / 0.050 (50 episodes) | \
         300,000 | 2.0 h | `0123456789` |",
        "| `av_nav_cpu_house` | house | AV-Nav | 0 | — | not evaluated: at update 120 when collected |",
        "- `apartment/av_nav`: AV-Nav, seed 0, update 200 (240,000 env steps): the selected checkpoint of \
         `av_nav_cpu_union`",
        // The verdicts: separate seed ranges on one bank, overlapping ones on the other.
        "**SA² beats AV-Nav** on unheard sounds here: ahead on every seed (SR [0.700–0.900] vs [0.300–0.500])",
        "with 3 and 3 seeds, ranges this far apart come about by chance with probability 0.05",
        "**Within the seed spread**: the seeds' SR ranges overlap (AV-Nav [0.200–0.500], SA² [0.350–0.600])",
        "AV-Nav w/o LP (classifier only) on apartment (Replica analogue): not run (3 seeds asked for)",
        "still training when collected, so not evaluated: `av_nav_cpu_house` (update 120 of 250)",
        "--budget-updates 250 --run runs/av_nav_cpu_union",
        "the first 100 episodes of the committed",
    ] {
        assert!(doc.contains(expected), "missing row:\n{expected}\nin:\n{doc}");
    }
    assert!(doc.contains("### house family (MP3D analogue)\n\n**Not run**"), "{doc}");
    assert!(doc.contains("**Not collected**: no `crate/cli/tests/fixtures/results/learning_curves.json`"), "{doc}");
    assert!(!doc.contains('†'), "runs trained on both banks have heard the pack's heard sounds");
    assert!(!doc.contains("cpu_house` | AV-Nav | 0 | embedded"), "a pending run has no numbers");
}

#[test]
fn check_passes_on_fresh_output_and_fails_naming_a_changed_doc() {
    let out = temp_dir("check");
    assert!(render(&fixture(), &out, false).status.success());
    let o = render(&fixture(), &out, true);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = out.join("RESULTS.md");
    let text = std::fs::read_to_string(&doc).unwrap();
    std::fs::write(&doc, text.replace("0.125", "0.126")).unwrap();
    let o = render(&fixture(), &out, true);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("RESULTS.md"), "{}", stderr(&o));
}

#[test]
fn a_malformed_results_file_is_an_error_naming_the_file_and_field() {
    let dir = temp_dir("malformed");
    let text = std::fs::read_to_string(fixture().join("evaluations.json")).unwrap();
    let broken = text.replacen("\"hearing\": \"unheard\"", "\"hearing\": 7", 1);
    assert_ne!(broken, text);
    std::fs::write(dir.join("evaluations.json"), broken).unwrap();
    let o = render(&dir, &dir, false);
    assert_eq!(o.status.code(), Some(1), "an error, not a panic: {}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("evaluations.json") && err.contains("runs[0].results[1].hearing"), "{err}");
    std::fs::write(dir.join("evaluations.json"), "{ not json").unwrap();
    let o = render(&dir, &dir, false);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("evaluations.json"), "{}", stderr(&o));
}

#[test]
fn a_missing_results_file_is_an_error_naming_it() {
    let dir = temp_dir("missing");
    let o = render(&dir, &dir, false);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(&dir.join("evaluations.json").display().to_string()), "{}", stderr(&o));
}

#[test]
fn the_committed_results_doc_matches_its_json() {
    let docs = workspace().join("docs");
    let o = render(&docs.join("results"), &docs, true);
    assert!(o.status.success(), "docs/RESULTS.md is out of date: {}", stderr(&o));
}

/// Every further results set, `docs/<name>/results/` rendered to `docs/<name>/RESULTS.md`.
#[test]
fn every_committed_further_results_set_matches_its_json() {
    let docs = workspace().join("docs");
    for entry in std::fs::read_dir(&docs).unwrap() {
        let set = entry.unwrap().path();
        if set.join("results/evaluations.json").is_file() {
            let o = render(&set.join("results"), &set, true);
            assert!(o.status.success(), "{}/RESULTS.md is out of date: {}", set.display(), stderr(&o));
        }
    }
}

#[test]
fn a_further_results_set_gets_its_preface_and_its_own_paths() {
    let set = temp_dir("preface");
    let results = set.join("results");
    std::fs::create_dir_all(&results).unwrap();
    for entry in std::fs::read_dir(fixture()).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            std::fs::copy(&path, results.join(path.file_name().unwrap())).unwrap();
        }
    }
    std::fs::write(results.join("PREFACE.md"), "**A longer budget for two runs.**\n").unwrap();
    let o = render(&results, &set, false);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc = std::fs::read_to_string(set.join("RESULTS.md")).unwrap();
    let (head, rest) = doc.split_once("-->\n\n").unwrap();
    assert!(head.contains(&format!("from {}/*.json", results.display())), "{head}");
    assert!(rest.starts_with("**A longer budget for two runs.**\n"), "{rest}");
    // Re-collecting and re-rendering it must name its own folders, not the main doc's.
    assert!(doc.contains(&format!("--out {}", results.display())), "{doc}");
    assert!(doc.contains(&format!("results render --results {} --doc ", results.display())), "{doc}");
    assert!(!doc.contains("docs/results/cache"), "{doc}");
}
