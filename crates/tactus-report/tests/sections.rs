//! The demo's sections end to end: each part's experiment runs (on synthetic datasets for paper
//! 001, in the simulation for paper 003), its section is written, and what the report, its JSON
//! and its CSV files say is checked against the results they come from.
use tactus_experiments::demo::{Budget, DemoContext};
use tactus_experiments::progress::Silent;
use tactus_experiments::stability::testdata;
use tactus_experiments::world::{
    FILE_001, FILE_001_EDGE, FILE_002, PAPER_002_NOVEL, PAPER_002_TRAINING,
};
use tactus_grasp::stability::Variant;
use tactus_report::{Report, Run};
use tactus_sim::Catalog;

fn context<'a>(dir: &std::path::Path, catalog: &'a Catalog) -> DemoContext<'a> {
    DemoContext {
        out: dir.to_path_buf(),
        seed: 1,
        catalog,
        progress: &Silent,
        budget: Budget::Reduced,
        note: &|_| (),
    }
}

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Every table cell of a section's JSON file, by table title: rows of cells as JSON values.
fn tables(v: &serde_json::Value) -> Vec<(String, Vec<Vec<serde_json::Value>>)> {
    v["blocks"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|b| b.get("table"))
        .map(|t| {
            let rows = t["rows"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r.as_array().unwrap().clone())
                .collect();
            (t["title"].as_str().unwrap().to_string(), rows)
        })
        .collect()
}

#[test]
fn the_stability_section_shows_the_studies_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let catalog = Catalog::default_catalog().unwrap();
    testdata::write_parquet(
        &dir.path().join(FILE_001),
        &testdata::records(&["detergent_bottle", "coffee_pot"], 40),
    );
    testdata::write_parquet(
        &dir.path().join(FILE_001_EDGE),
        &testdata::records(&["box"], 30),
    );
    let list: Vec<&str> = PAPER_002_TRAINING
        .iter()
        .chain(&PAPER_002_NOVEL)
        .map(|(o, _)| *o)
        .collect();
    testdata::write_parquet(&dir.path().join(FILE_002), &testdata::records(&list, 15));
    let ctx = context(dir.path(), &catalog);
    let r = tactus_experiments::stability::demo(&ctx).unwrap();
    assert_eq!((r.studies.len(), r.curves.len()), (2, 2));
    let mut report = Report::new("test").with_run(Run::this_process(1));
    tactus_report::stability::section(&mut report, &r, dir.path()).unwrap();
    // Table I, the edge, the pooled objects, two curve tables, calibration, selection,
    // cross-object.
    assert_eq!(report.sections()[0].tables().count(), 8);
    report.write(dir.path()).unwrap();
    for f in [
        "stability_fig6_detergent_bottle.png",
        "stability_fig6_coffee_pot.svg",
        "stability_reliability_box.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    let v = json(
        &dir.path()
            .join(Report::results_file(report.sections()[0].heading())),
    );
    let t = tables(&v);
    let (title, rows) = &t[0];
    assert!(title.starts_with("Table I"), "{title}");
    // A row per object and variant, KLR's rate as the study computed it, the paper's beside.
    assert_eq!(rows.len(), 6);
    for (row, (study, variant)) in rows.iter().zip(
        r.studies
            .iter()
            .flat_map(|s| s.variants.iter().map(move |v| (s, v))),
    ) {
        assert_eq!(row[0]["text"], study.object.as_str());
        let ours = &row[3]["compared"]["ours"]["percent"]["fraction"];
        assert_eq!(ours.as_f64().unwrap(), variant.accuracy(), "{row:?}");
        let paper = &row[3]["compared"]["paper"]["percent"]["fraction"];
        let expected = tactus_experiments::stability::paper_rate(&study.object, variant.variant);
        assert_eq!(paper.as_f64(), expected, "{row:?}");
        // The nested estimate beside it, from the same study.
        let nested = &row[4]["value"]["percent"]["fraction"];
        assert_eq!(nested.as_f64(), Some(variant.nested_accuracy()), "{row:?}");
    }
    // The header says which KLR column is which.
    let section = &report.sections()[0];
    let table_i = section.tables().next().unwrap();
    assert_eq!(
        &table_i.header()[3..5],
        ["KLR, best grid point", "KLR, nested CV"]
    );
    // The pooled objects: a row per variant, stratified beside leave-one-object-out (best
    // grid point, nested), as the pooled study found them.
    let (title, rows) = t
        .iter()
        .find(|(title, _)| title.contains("pooled"))
        .expect("the pooled table");
    assert!(
        title.contains("detergent_bottle, coffee_pot, box"),
        "{title}"
    );
    assert_eq!(rows.len(), 3);
    for (row, v) in rows.iter().zip(&r.pooled.variants) {
        let cell = |k: usize| row[k]["value"]["percent"]["fraction"].as_f64();
        assert_eq!(cell(1), Some(v.stratified.best().1.pooled.accuracy));
        assert_eq!(cell(2), Some(v.grouped.best().1.pooled.accuracy));
        assert_eq!(cell(3), Some(v.grouped_nested.pooled.accuracy));
        assert_eq!(cell(4), Some(v.grouped_baselines.majority.pooled.accuracy));
        assert_eq!(v.grouped.folds, 3);
    }
    // The cross-object table: KLR with the object block first, its novel accuracy as found.
    let (title, rows) = t.last().unwrap();
    assert!(title.contains("novel"), "{title}");
    let klr = &r.cross_object.scores[0];
    assert_eq!(
        rows[0][2]["value"]["percent"]["fraction"].as_f64().unwrap(),
        klr.novel.accuracy
    );
    assert!(r.studies[0].variant(Variant::TactilePose).is_some());
    // The results themselves serialise, numbers as numbers.
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(
        v["cross_object"]["scores"][0]["novel"]["accuracy"].as_f64(),
        Some(klr.novel.accuracy)
    );
    assert_eq!(v["studies"][1]["object"], "coffee_pot");
}

#[test]
fn the_control_section_shows_and_writes_the_trials_numbers() {
    let catalog = Catalog::default_catalog().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let ctx = context(dir.path(), &catalog);
    let r = tactus_experiments::control::demo(&ctx).unwrap();
    let trials = tactus_experiments::control::trials_for(Budget::Reduced);
    assert_eq!(r.results.len(), 2 * 4 * trials);
    let mut report = Report::new("control demo");
    let pictures = tactus_experiments::control::demo_pictures(&ctx, &r).unwrap();
    tactus_report::control::section(&mut report, &r, &pictures, dir.path()).unwrap();
    let html = std::fs::read_to_string(report.write(dir.path()).unwrap()).unwrap();
    assert!(html.contains("Paper 003"));
    // The stages drawn are linked, each beside its heat maps.
    for series in pictures.drawn() {
        assert!(series.reproduced, "{}", series.title);
        assert!(!series.shots.is_empty());
        for shot in &series.shots {
            let name = shot
                .image
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned();
            assert!(shot.image.is_file() && html.contains(&name), "{name}");
            let stem = shot
                .image
                .file_stem()
                .unwrap()
                .to_string_lossy()
                .into_owned();
            assert!(html.contains(&format!("tactile_{stem}.svg")), "{stem}");
        }
    }
    for f in [
        "control_a.mcap",
        "control_b.mcap",
        "control_a_lowpass.svg",
        "control_b_highpass.png",
        "foxglove_layout.json",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    // The Foxglove layout plots each finger's pressures from the recording's cycle channel.
    let layout = json(&dir.path().join("foxglove_layout.json"));
    let paths = layout["configById"]["Plot!pressures"]["paths"]
        .as_array()
        .unwrap();
    assert_eq!(paths.len(), 2 * r.recordings[0].fingers);
    assert_eq!(r.recordings[0].fingers, 3);
    assert_eq!(paths[0]["value"], "/tactus/controller/cycle.f_obs[0]");
    // The per-trial CSV: one line a trial, and its success column adds up to each summary.
    let text = std::fs::read_to_string(dir.path().join("pick_place_trials.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (object, controller, success) = (col("object"), col("controller"), col("success"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), r.results.len());
    for s in &r.summaries {
        let placed = rows
            .iter()
            .filter(|f| f[object] == s.object && f[controller] == s.controller)
            .filter(|f| f[success] == "true")
            .count();
        assert_eq!(placed, s.success, "{} {}", s.object, s.controller);
    }
    // The summary CSV holds the summaries' counts.
    let text = std::fs::read_to_string(dir.path().join("pick_place_summary.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + r.summaries.len());
    let can_improved = r
        .summaries
        .iter()
        .find(|s| s.object == "pringles_can" && s.controller == "improved")
        .unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("pringles_can,improved,"))
        .unwrap();
    assert!(
        line.ends_with(&format!(",{}", can_improved.success)),
        "{line}"
    );
    // The improved controller places the can, which the faithful one drops.
    let can_faithful = r
        .summaries
        .iter()
        .find(|s| s.object == "pringles_can" && s.controller == "faithful")
        .unwrap();
    assert!(
        can_improved.success > can_faithful.success,
        "{can_improved:?} {can_faithful:?}"
    );
    // The results themselves serialise.
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(
        v["summaries"][3]["success"].as_u64(),
        Some(r.summaries[3].success as u64)
    );
    assert_eq!(v["results"].as_array().unwrap().len(), r.results.len());
    // The section's JSON: the table's success share of each class is the summary's.
    let v = json(
        &dir.path()
            .join(Report::results_file(report.sections()[0].heading())),
    );
    let t = tables(&v);
    let (_, rows) = &t[0];
    assert_eq!(rows.len(), r.summaries.len());
    for (row, s) in rows.iter().zip(&r.summaries) {
        let share = row.last().unwrap()["value"]["percent"]["fraction"]
            .as_f64()
            .unwrap();
        // Shares of every trial, physics failures included.
        let expected = s.success as f64 / s.trials as f64;
        assert!((share - expected).abs() < 1e-12, "{row:?} {s:?}");
    }
}

#[test]
fn the_world_section_tables_each_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("g.parquet");
    let records = testdata::records(&["box", "mug"], 12);
    testdata::write_parquet(&file, &records);
    let data = tactus_io::dataset::read(&file).unwrap();
    let summary = tactus_io::summary::summarize(&data);
    let results = tactus_experiments::world::WorldResults {
        datasets: vec![tactus_experiments::world::DatasetMix {
            title: "mix".into(),
            file: "g.parquet".into(),
            params: tactus_sim::collect::CollectionParams {
                hand: "sdh".into(),
                seed: 3,
                protocol: tactus_sim::collect::Protocol::Edge {
                    direction: [0.0, 1.0, 0.0],
                    extent: 0.05,
                },
                trial: Default::default(),
                shard: None,
            },
            counts: vec![("box".into(), 12), ("mug".into(), 12)],
            summary: summary.clone(),
            collection: tactus_experiments::collection::CollectionReport {
                out: file.clone(),
                run: 0,
                total: 24,
                skipped: vec![],
            },
        }],
        pictures: tactus_experiments::pictures::Pictures::Missing {
            reason: "no EGL display".into(),
        },
    };
    let mut report = Report::new("world");
    tactus_report::world::section(&mut report, &results, dir.path()).unwrap();
    // Without a renderer the section says why the pictures are missing.
    let html = report.to_html(dir.path()).unwrap();
    assert!(html.contains("no EGL display"), "{html}");
    let t: Vec<_> = report.sections()[0].tables().collect();
    assert_eq!(t.len(), 1);
    // A row per (object, configuration) and one for all.
    assert_eq!(t[0].rows().len(), summary.groups.len() + 1);
    let shown = t[0].to_terminal();
    assert!(shown.contains("24"), "{shown}");
    // The command that makes the dataset alone.
    let cmd = tactus_report::world::collect_command(&results.datasets[0]);
    assert_eq!(
        cmd,
        "tactus sim collect --hand sdh --objects box,mug --per-object 12,12 --seed 3 \
         --protocol edge --edge-direction 0,1,0 --edge-extent 0.05 --out g.parquet"
    );
    let v = serde_json::to_value(&results).unwrap();
    let groups = v["datasets"][0]["summary"]["groups"].as_array().unwrap();
    assert_eq!(groups.len(), summary.groups.len());
    assert_eq!(v["datasets"][0]["summary"]["total"]["trials"], 24);
}

#[test]
fn the_reflex_section_shows_table_i_beside_the_papers_figures() {
    use std::collections::BTreeMap;
    use tactus_experiments::reflex::{Rates, ReflexResult, ToolResult, VariantResult};
    let tool = |ih: f64, mp: f64, paper: Option<(f64, f64)>| ToolResult {
        in_hand: ih,
        manipulation: mp,
        trials: 6,
        in_hand_ci: [0.3, 0.9],
        manipulation_ci: [0.2, 0.8],
        secure_within_budget: 0.5,
        mean_moves: 2.5,
        unstable: 0,
        practical: true,
        paper: paper.map(|(a, b)| Rates {
            in_hand: a,
            manipulation: b,
        }),
    };
    let variant = |mp: f64, acc: f64| VariantResult {
        tools: BTreeMap::from([
            ("drill".to_string(), tool(0.5, mp, Some((1.0, 1.0)))),
            ("level".to_string(), tool(0.25, 0.25, Some((0.83, 0.67)))),
        ]),
        total: Rates {
            in_hand: 0.4,
            manipulation: 0.3,
        },
        practical_total: Rates {
            in_hand: 0.45,
            manipulation: mp,
        },
        state_accuracy: acc,
        terms: vec!["d_index".into()],
        llr_pvalue: 1e-9,
        training_tools: vec!["drill".into()],
    };
    let faithful = variant(0.35, 0.8);
    let pressure = variant(0.41, 0.917);
    let r = ReflexResult {
        seed: 1,
        train_seed: None,
        trials_per_tool: 6,
        pull_force: 20.0,
        tools: faithful.tools.clone(),
        total: faithful.total.clone(),
        practical_total: faithful.practical_total.clone(),
        state_accuracy: 0.8,
        terms: faithful.terms.clone(),
        paper_terms: vec!["d_index*d_pinky".into(), "d_middle*d_pinky".into()],
        paper_state_accuracy: 0.89,
        paper_total: Rates {
            in_hand: 0.98,
            manipulation: 0.6,
        },
        paper_practical_total: Rates {
            in_hand: 0.97,
            manipulation: 0.73,
        },
        variants: BTreeMap::from([
            ("faithful".to_string(), faithful),
            ("pressure".to_string(), pressure),
        ]),
    };
    let dir = tempfile::tempdir().unwrap();
    let mut report = Report::new("reflex");
    let pictures = tactus_experiments::pictures::Pictures::Missing {
        reason: "no display".into(),
    };
    tactus_report::reflex::section(&mut report, &r, &pictures, dir.path()).unwrap();
    // The totals and one Table I per model.
    assert_eq!(report.sections()[0].tables().count(), 3);
    report.write(dir.path()).unwrap();
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    let summary = &html[html.find("id=\"summary\"").unwrap()..];
    // The headline: paper 73%, faithful 35%, the best variant (pressure) 41%.
    assert!(summary.contains(">73%<") && summary.contains(">35%<") && summary.contains(">41%<"));
    assert!(summary.contains("improved: pressure"), "{summary}");
    // Without a renderer the section says why it has no pictures.
    assert!(
        html.contains("No pictures of the reflex&#39;s steps")
            || html.contains("No pictures of the reflex's steps")
    );
    assert!(html.contains("(no display)"));
    let v = json(
        &dir.path()
            .join(Report::results_file(report.sections()[0].heading())),
    );
    let t = tables(&v);
    let (_, totals) = &t[0];
    assert_eq!(totals.len(), 2);
    let practical = &totals[0][5]["compared"];
    assert_eq!(
        practical["ours"]["percent"]["fraction"].as_f64(),
        Some(0.35)
    );
    assert_eq!(
        practical["paper"]["percent"]["fraction"].as_f64(),
        Some(0.73)
    );
    // The variant rows carry no paper figure: the paper ran the faithful model only.
    assert!(totals[1][5]["compared"]["paper"].is_null());
    let (title, drill) = &t[1];
    assert!(title.contains("faithful"), "{title}");
    assert_eq!(drill[0][0]["text"], "drill");
}
