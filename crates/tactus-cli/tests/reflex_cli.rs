//! `tactus reflex` end to end on a small budget: collect, train, explain, servo with an MCAP
//! recording, and the refusals of bad input.
use std::process::{Command, Output};

fn tactus(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tactus"))
        .args(args)
        .output()
        .expect("tactus runs")
}

fn ok(o: &Output) -> String {
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    assert!(o.status.success(), "stdout:\n{out}\nstderr:\n{err}");
    out
}

#[test]
fn collect_train_explain_servo_and_record() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    std::fs::write(p("small.toml"), "placements = 3\nreadings = 3\n").unwrap();
    let out = ok(&tactus(&[
        "reflex",
        "collect",
        "--tool",
        "drill",
        "--config",
        &p("small.toml"),
        "--out",
        &p("drill.json"),
    ]));
    assert!(out.contains("72 readings of 8 states"), "{out}");
    let out = ok(&tactus(&[
        "reflex",
        "train",
        "--data",
        &p("drill.json"),
        "--config",
        &p("small.toml"),
        "--out",
        &p("model.json"),
    ]));
    assert!(out.contains("Decision rule"), "{out}");
    let out = ok(&tactus(&["reflex", "explain", &p("model.json")]));
    for needle in ["coef", "std err", "P>|z|", "LR test", "Validation accuracy"] {
        assert!(out.contains(needle), "{needle} missing:\n{out}");
    }
    let out = ok(&tactus(&[
        "reflex",
        "servo",
        "--model",
        &p("model.json"),
        "--tool",
        "screwdriver",
        "--config",
        &p("small.toml"),
        "--record",
        &p("run.mcap"),
    ]));
    assert!(out.contains("in hand:"), "{out}");
    let mcap = tactus_io::mcap::McapReader::open(
        std::path::Path::new(&p("run.mcap")),
        "tactus-reflex-run",
        1,
    )
    .unwrap();
    let topics: Vec<String> = mcap
        .topics()
        .unwrap()
        .into_iter()
        .map(|t| t.topic)
        .collect();
    for t in ["/reflex/joints", "/reflex/probabilities", "/reflex/action"] {
        assert!(topics.iter().any(|x| x == t), "{t} missing from {topics:?}");
    }
}

#[test]
fn bad_models_and_tools_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"format\": \"nope\"}").unwrap();
    let o = tactus(&["reflex", "explain", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.json"), "{err}");
    let o = tactus(&[
        "reflex",
        "collect",
        "--tool",
        "mug",
        "--out",
        dir.path().join("x.json").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("holster"), "{err}");
}
