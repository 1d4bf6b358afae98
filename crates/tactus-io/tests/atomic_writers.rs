//! Every model, dataset, table, plot and result Tactus writes goes through
//! `tactus_io::atomic` (a temporary file, fsync, rename): a kill leaves the old file or the new
//! one, never half of one. This test keeps it so: outside `atomic.rs` and the MCAP recorder
//! (which streams by design, see `mcap.rs`), no library or binary source opens a file for
//! writing itself. Test code (after a file's `#[cfg(test)]`) may.
use std::path::{Path, PathBuf};

/// Calls that create or overwrite a file in place.
const WRITERS: [&str; 4] = [
    "fs::write(",
    "File::create(",
    "OpenOptions",
    "BufWriter::new(File",
];
/// The files allowed to hold them, and why: the atomic helper itself, and the recorder.
const ALLOWED: [&str; 2] = ["tactus-io/src/atomic.rs", "tactus-io/src/mcap.rs"];

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_source_writes_a_file_in_place() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for c in std::fs::read_dir(&crates).unwrap() {
        let src = c.unwrap().path().join("src");
        if src.is_dir() {
            sources(&src, &mut files);
        }
    }
    assert!(files.len() > 50, "found only {} sources", files.len());
    let mut offenders = Vec::new();
    for f in &files {
        let name = f.to_string_lossy().replace('\\', "/");
        if ALLOWED.iter().any(|a| name.ends_with(a)) || name.ends_with("/tests.rs") {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        for (i, line) in code.lines().enumerate() {
            let line = line.trim_start();
            if !line.starts_with("//") && WRITERS.iter().any(|w| line.contains(w)) {
                offenders.push(format!("{name}:{}: {line}", i + 1));
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "write through tactus_io::atomic instead:\n{}",
        offenders.join("\n")
    );
}
