//! `tactus stability` end to end on a user's CSV table: cross-validate, train, predict into a
//! new file, and the refusals of bad input (missing columns, NaN, a model of another layout).
use std::path::Path;
use std::process::{Command, Output};

fn tactus(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tactus"))
        .args(args)
        .output()
        .expect("tactus runs")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Stable iff the first two cells lie inside a circle: a non-linear boundary.
fn write_table(path: &Path, n: usize) {
    let mut s = String::from("id,cell_0,cell_1,cell_2,ok\n");
    for i in 0..n {
        let a = (i as f64 * 0.77).sin() * 1.5;
        let b = (i as f64 * 1.31).cos() * 1.5;
        let c = (i as f64 * 0.13).sin();
        let ok = u8::from(a * a + b * b < 1.2);
        s.push_str(&format!("{i},{a},{b},{c},{ok}\n"));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn csv_cross_validate_train_predict() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("mine.csv");
    write_table(&data, 60);
    let d = data.to_str().unwrap();
    let cfg = dir.path().join("grid.toml");
    std::fs::write(
        &cfg,
        "sigma_t = [0.5, 1.0, 2.0]\nc = [1.0, 0.01]\nfolds = 5\n",
    )
    .unwrap();
    let c = cfg.to_str().unwrap();
    let cv = tactus(&[
        "stability",
        "cv",
        "--data",
        d,
        "--label",
        "ok",
        "--feature-prefix",
        "cell_",
        "--config",
        c,
    ]);
    let (out, err) = text(&cv);
    assert!(cv.status.success(), "{err}");
    assert!(
        out.contains("accuracy over the whole grid") && out.contains("c=0.01"),
        "{out}"
    );
    assert!(out.contains("majority class"), "{out}");
    let model = dir.path().join("model.json");
    let m = model.to_str().unwrap();
    let tr = tactus(&[
        "stability",
        "train",
        "--data",
        d,
        "--label",
        "ok",
        "--features",
        "cell_0,cell_1",
        "--config",
        c,
        "--out",
        m,
    ]);
    assert!(tr.status.success(), "{}", text(&tr).1);
    assert!(model.exists());
    let pred = dir.path().join("scored.csv");
    let p = pred.to_str().unwrap();
    let pr = tactus(&[
        "stability",
        "predict",
        "--model",
        m,
        "--data",
        d,
        "--out",
        p,
    ]);
    assert!(pr.status.success(), "{}", text(&pr).1);
    let scored = std::fs::read_to_string(&pred).unwrap();
    assert!(scored.starts_with("id,cell_0,cell_1,cell_2,ok,p_stable\n"));
    assert_eq!(scored.lines().count(), 61);
    // Predicting over the input itself is refused.
    let same = tactus(&[
        "stability",
        "predict",
        "--model",
        m,
        "--data",
        d,
        "--out",
        d,
    ]);
    assert!(!same.status.success());
    // A table without the model's columns.
    let other = dir.path().join("other.csv");
    std::fs::write(&other, "cell_0,x\n1,2\n").unwrap();
    let o = tactus(&[
        "stability",
        "predict",
        "--model",
        m,
        "--data",
        other.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert!(!o.status.success() && err.contains("cell_1"), "{err}");
    // A table model given a Parquet file reads it as a table: a missing file is named.
    let g = tactus(&[
        "stability",
        "predict",
        "--model",
        m,
        "--data",
        "grasps.parquet",
    ]);
    let (_, err) = text(&g);
    assert!(
        !g.status.success() && err.contains("grasps.parquet"),
        "{err}"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let nan = dir.path().join("nan.csv");
    std::fs::write(&nan, "cell_0,cell_1,ok\n0.1,NaN,1\n0.2,0.3,0\n").unwrap();
    let good = dir.path().join("good.csv");
    write_table(&good, 20);
    let (n, g) = (nan.to_str().unwrap(), good.to_str().unwrap());
    let cases: [(&str, &[&str], &str); 5] = [
        (
            n,
            &["--label", "ok", "--features", "cell_0,cell_1"],
            "not a finite number",
        ),
        (
            g,
            &["--label", "ok", "--features", "cell_9"],
            "no column named \"cell_9\"",
        ),
        (
            g,
            &["--label", "id", "--features", "cell_0"],
            "it must hold two (name the stable one with --stable-value)",
        ),
        (g, &["--features", "cell_0"], "--label"),
        (g, &["--label", "ok"], "--features"),
    ];
    for (d, extra, needle) in cases {
        let mut args = vec!["stability", "cv", "--data", d];
        args.extend_from_slice(extra);
        let o = tactus(&args);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "{extra:?}");
        assert!(err.contains(needle), "{extra:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// A table as users bring them: an object name, a text label, a free-text note and an unused
/// numeric column beside the features.
fn write_mixed_table(path: &Path, n: usize) {
    let mut s = String::from("object,trial,e_0,e_1,pose_x,verdict,note,temperature\n");
    for i in 0..n {
        let a = (i as f64 * 0.77).sin() * 1.5;
        let b = (i as f64 * 1.31).cos() * 1.5;
        let x = (i as f64 * 0.29).sin() * 0.02;
        let verdict = if a * a + b * b < 1.2 {
            "held"
        } else {
            "dropped"
        };
        let object = ["mug", "box", "can", "ball"][i % 4];
        s.push_str(&format!(
            "{object},{i},{a},{b},{x},{verdict},run {i} ok,{}\n",
            20 + i % 5
        ));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn mixed_table_grouped_and_nested() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("mixed.csv");
    write_mixed_table(&data, 64);
    let cfg = dir.path().join("grid.toml");
    std::fs::write(&cfg, "sigma_t = [0.5, 2.0]\nc = [1.0, 0.01]\nfolds = 4\n").unwrap();
    let base = [
        "stability",
        "cv",
        "--data",
        data.to_str().unwrap(),
        "--label",
        "verdict",
        "--stable-value",
        "held",
        "--feature-prefix",
        "e_,pose_",
        "--config",
        cfg.to_str().unwrap(),
    ];
    // Stratified outer folds, nested, the results also as JSON.
    let json = dir.path().join("cv.json");
    let mut args = base.to_vec();
    args.extend(["--nested", "--json", json.to_str().unwrap()]);
    let cv = tactus(&args);
    let (out, err) = text(&cv);
    assert!(cv.status.success(), "{err}");
    assert!(out.contains("4-fold stratified CV"), "{out}");
    let best = out.lines().find(|l| l.contains("  best ")).expect(&out);
    let nested = out
        .lines()
        .find(|l| l.contains("nested accuracy"))
        .expect(&out);
    assert!(
        best.contains("accuracy") && nested.contains("optimistic"),
        "{out}"
    );
    assert!(
        nested.contains("4 outer folds") && nested.contains("(4 inner"),
        "{nested}"
    );
    let pct = |line: &str, after: &str| -> f64 {
        let rest = &line[line.find(after).expect(line) + after.len()..];
        let num: String = rest
            .trim_start()
            .chars()
            .take_while(|c| c.is_ascii_digit() || *c == '.')
            .collect();
        num.parse().expect(line)
    };
    let nested_acc = pct(nested, "nested accuracy");
    assert!(nested_acc > 60.0 && nested_acc <= 100.0, "{nested}");
    // The JSON holds the same figures: the nested accuracy as printed, every grid point.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["run"]["seed"].as_u64(), Some(1), "{v}");
    assert_eq!(v["cv"]["search"]["points"].as_array().unwrap().len(), 4);
    let nested_json = v["nested"]["pooled"]["accuracy"]
        .as_f64()
        .expect("nested pooled accuracy");
    assert!(
        (100.0 * nested_json - nested_acc).abs() < 0.06,
        "{nested_json} vs {nested}"
    );
    assert!(v["baselines"].is_object());
    // Without --nested there is no nested line; the same seed gives the same figures.
    let plain = tactus(&base);
    let (plain_out, _) = text(&plain);
    assert!(plain.status.success() && !plain_out.contains("nested accuracy"));
    assert!(plain_out.contains(best), "{plain_out}");
    // Grouped by object, nested: the outer folds hold whole objects out, and so do the inner
    // ones (three objects left to train on in each outer fold).
    let mut args = base.to_vec();
    args.extend(["--group", "object", "--nested"]);
    let g = tactus(&args);
    let (gout, gerr) = text(&g);
    assert!(g.status.success(), "{gerr}");
    assert!(gout.contains("grouped (whole groups held out)"), "{gout}");
    let gn = gout
        .lines()
        .find(|l| l.contains("nested accuracy"))
        .expect(&gout);
    assert!(
        gn.contains("4 outer grouped folds") && gn.contains("(3 inner"),
        "{gn}"
    );
    // A label value outside the two is refused, naming the column.
    let bad = dir.path().join("bad.csv");
    let mut s = std::fs::read_to_string(&data).unwrap();
    s = s.replacen("held", "hold", 1);
    std::fs::write(&bad, s).unwrap();
    let mut args = base.to_vec();
    args[3] = bad.to_str().unwrap();
    let b = tactus(&args);
    let (_, berr) = text(&b);
    assert!(!b.status.success() && berr.contains("verdict"), "{berr}");
}

/// A table shaped like the public tactile grasp-stability ones: grasps of several named
/// objects, electrode columns, a 0/1 `failed` column (1 = the grasp failed) and columns that
/// are none of these (an id, a date, an operator, a set point, a note).
fn write_failed_table(path: &Path, n: usize) -> (String, usize) {
    let electrodes = 12;
    let mut header = String::from("trial_id,date,object,operator");
    for e in 0..electrodes {
        header.push_str(&format!(",electrode_{e}"));
    }
    header.push_str(",failed,force_setpoint,notes\n");
    let mut s = header.clone();
    let mut held = 0;
    for i in 0..n {
        let p = 0.2 + 1.8 * ((i as f64 * 0.61).sin() * 0.5 + 0.5);
        let c = (i as f64 * 1.37).cos();
        let failed = u8::from(1.5 * (p - 1.0) - 0.8 * c * c <= 0.0);
        held += usize::from(failed == 0);
        s.push_str(&format!(
            "{i},2019-05-{:02},obj_{},op{}",
            1 + i % 28,
            i % 8,
            i % 2
        ));
        for e in 0..electrodes {
            let d = (e as f64 - 6.0 - 3.0 * c) / 4.0;
            s.push_str(&format!(",{:.4}", p * (-d * d).exp()));
        }
        s.push_str(&format!(",{failed},{}.5,run {i}\n", 5 + i % 10));
    }
    std::fs::write(path, s).unwrap();
    (header, held)
}

#[test]
fn failed_column_table_as_the_user_story_words_it() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("grasps.csv");
    let (header, held) = write_failed_table(&data, 96);
    let cfg = dir.path().join("grid.toml");
    std::fs::write(&cfg, "sigma_t = [1.0, 4.0]\nc = [1.0, 0.01]\nfolds = 4\n").unwrap();
    let d = data.to_str().unwrap();
    let json = dir.path().join("cv.json");
    let common = [
        "--data",
        d,
        "--label",
        "failed",
        "--stable-value",
        "0",
        "--feature-prefix",
        "electrode_",
        "--config",
        cfg.to_str().unwrap(),
    ];
    let mut args = vec!["stability", "cv"];
    args.extend(common);
    args.extend(["--group", "object", "--nested", "--json"]);
    args.push(json.to_str().unwrap());
    let cv = tactus(&args);
    let (out, err) = text(&cv);
    assert!(cv.status.success(), "{err}");
    // The columns not read are listed, once, and only those.
    let ignored: Vec<&str> = out.lines().filter(|l| l.contains("ignored")).collect();
    assert_eq!(ignored.len(), 1, "{out}");
    assert!(
        ignored[0].ends_with(": trial_id, date, operator, force_setpoint, notes"),
        "{}",
        ignored[0]
    );
    // 0 in `failed` is a stable grasp.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["cv"]["n_stable"].as_u64(), Some(held as u64), "{v}");
    assert_eq!(v["cv"]["grouped"].as_bool(), Some(true));
    // Grouped and nested: the best grid point's figure and the nested one, each said.
    assert!(out.contains("grouped (whole groups held out)"), "{out}");
    let nested = out
        .lines()
        .find(|l| l.trim_start().starts_with("nested accuracy"))
        .expect(&out);
    assert!(
        nested.contains("4 outer grouped folds") && nested.contains("optimistic"),
        "{nested}"
    );
    assert!(v["nested"]["pooled"]["accuracy"].is_f64());
    // Train on the same table, score it: every input column kept, p_stable added.
    let model = dir.path().join("model.json");
    let mut args = vec!["stability", "train"];
    args.extend(common);
    args.extend(["--out", model.to_str().unwrap()]);
    let tr = tactus(&args);
    assert!(tr.status.success(), "{}", text(&tr).1);
    let scored = dir.path().join("scored.csv");
    let pr = tactus(&[
        "stability",
        "predict",
        "--model",
        model.to_str().unwrap(),
        "--data",
        d,
        "--out",
        scored.to_str().unwrap(),
    ]);
    assert!(pr.status.success(), "{}", text(&pr).1);
    let input = std::fs::read_to_string(&data).unwrap();
    let output = std::fs::read_to_string(&scored).unwrap();
    assert!(
        output.starts_with(&format!("{},p_stable\n", header.trim_end())),
        "{output}"
    );
    assert_eq!(output.lines().count(), input.lines().count());
    for (a, b) in input.lines().zip(output.lines()).skip(1) {
        let (kept, p) = b.rsplit_once(',').unwrap();
        assert_eq!(kept, a);
        let p: f64 = p.parse().unwrap();
        assert!((0.0..=1.0).contains(&p), "{b}");
    }
}
