//! Bad input, refused clearly: every file of the corpus in `tests/bad_inputs/` (its
//! `manifest.toml` says which command reads each file and what is wrong with it) is given to
//! the command that reads it, and the command must fail without a panic, with an error that
//! names the file and the place (key, line, column or field) that is wrong.
//!
//! The binary corpus files (Parquet, MCAP) are made by [`binary`]; a test checks that the
//! committed files are what it makes, and `TACTUS_WRITE_BAD_INPUTS=1 cargo test -p tactus-cli
//! --test bad_inputs` rewrites them.
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;

#[path = "bad_inputs/binary.rs"]
mod binary;

/// One entry of the manifest.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    /// The corpus file.
    file: String,
    /// The command line; `{file}` is the corpus file, `{out}` a fresh directory for outputs,
    /// `{support}` the corpus's `support/` directory of valid companions.
    run: Vec<String>,
    /// What the error must name besides the file: a key, a line, a column, a field.
    place: String,
    /// What is wrong with the file.
    why: String,
    /// Read as the only object of a catalog (`TACTUS_ASSETS` pointing at a directory whose
    /// `objects/` holds the file alone).
    #[serde(default)]
    catalog: bool,
    /// Other corpus files this case reads through `file` (a hand's MJCF); the error may name
    /// the one that is wrong instead of `file`.
    #[serde(default)]
    also: Vec<String>,
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    case: Vec<Case>,
}

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs")
}

fn manifest() -> Manifest {
    let text = std::fs::read_to_string(corpus().join("manifest.toml")).unwrap();
    toml::from_str(&text).unwrap()
}

/// Runs one case; `Err` says how the command failed to refuse the file clearly.
fn run_case(case: &Case) -> Result<(), String> {
    let dir = corpus();
    let out = tempfile::tempdir().unwrap();
    let file = dir.join(&case.file);
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tactus"));
    if case.catalog {
        let objects = out.path().join("assets/objects");
        std::fs::create_dir_all(&objects).unwrap();
        std::fs::copy(&file, objects.join(&case.file)).unwrap();
        cmd.env("TACTUS_ASSETS", out.path().join("assets"));
    }
    let args = case.run.iter().map(|a| {
        a.replace("{file}", file.to_str().unwrap())
            .replace("{out}", out.path().to_str().unwrap())
            .replace("{support}", dir.join("support").to_str().unwrap())
    });
    let o: Output = cmd.args(args).output().expect("tactus runs");
    let err = String::from_utf8_lossy(&o.stderr);
    let problem = if o.status.success() {
        Some("the command succeeded")
    } else if o.status.code() == Some(101) || err.contains("panicked at") {
        Some("the command panicked")
    } else if !std::iter::once(&case.file)
        .chain(&case.also)
        .any(|f| err.contains(f.as_str()))
    {
        Some("the error does not name the file")
    } else if !err.contains(&case.place) {
        Some("the error does not name the place")
    } else {
        None
    };
    match problem {
        None => Ok(()),
        Some(p) => Err(format!(
            "{} ({}): {p} (expected {:?}); `tactus {}` said:\n{err}",
            case.file,
            case.why,
            case.place,
            case.run.join(" ")
        )),
    }
}

/// Every corpus file is refused, without a panic, naming the file and the place. The cases
/// run on a few threads of one binary: the corpus takes seconds.
#[test]
fn every_bad_input_is_refused_naming_the_file_and_the_place() {
    let cases = manifest().case;
    let next = Mutex::new(cases.iter());
    let failures = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                loop {
                    let Some(case) = next.lock().unwrap().next() else {
                        break;
                    };
                    if let Err(e) = run_case(case) {
                        failures.lock().unwrap().push(e);
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} bad inputs were not refused clearly:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// The manifest and the directory agree: every file is described once, every described file
/// exists, and the corpus is not trivially small.
#[test]
fn the_manifest_covers_the_corpus() {
    let m = manifest();
    let mut described = BTreeSet::new();
    for c in &m.case {
        assert!(!c.why.is_empty() && !c.place.is_empty(), "{}", c.file);
        assert!(
            c.run.iter().any(|a| a.contains("{file}")) || c.catalog,
            "{}",
            c.file
        );
        for f in std::iter::once(&c.file).chain(&c.also) {
            assert!(described.insert(f.clone()), "{f} is described twice");
        }
    }
    let on_disk: BTreeSet<String> = std::fs::read_dir(corpus())
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| e.file_name().into_string().unwrap())
        .filter(|n| n != "manifest.toml" && n != "README.md")
        .collect();
    assert_eq!(on_disk, described, "files on disk against the manifest");
    assert!(on_disk.len() >= 60, "only {} bad inputs", on_disk.len());
}

/// The committed binary files are what [`binary::write_all`] makes, so the generator is the
/// documentation of what each holds; `TACTUS_WRITE_BAD_INPUTS=1` rewrites them.
#[test]
fn the_binary_files_are_what_the_generator_makes() {
    let fresh = tempfile::tempdir().unwrap();
    let files = binary::write_all(fresh.path());
    let rewrite = std::env::var_os("TACTUS_WRITE_BAD_INPUTS").is_some();
    for name in files {
        let made = std::fs::read(fresh.path().join(&name)).unwrap();
        let committed = corpus().join(&name);
        if rewrite {
            std::fs::write(&committed, &made).unwrap();
        }
        let on_disk = std::fs::read(&committed).unwrap_or_default();
        assert!(
            made == on_disk,
            "{name} differs from what the generator makes: run \
             TACTUS_WRITE_BAD_INPUTS=1 cargo test -p tactus-cli --test bad_inputs"
        );
    }
}
