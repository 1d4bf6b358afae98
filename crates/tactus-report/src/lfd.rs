//! Paper 004's results for reading: Tables I and II (the confusion matrices at the grasp's
//! completion and at half of it, the paper's beside), the improved and coarse recognisers on
//! the same demonstrations, the posture mapping's held-out joint errors, the likelihoods over
//! one grasp (Fig. 6) and the confusion matrices as images.
use std::path::Path;

use tactus_experiments::pictures::{Pictures, Series};

use tactus_experiments::lfd::simulate::Source;
use tactus_experiments::lfd::{Confusion, LfdResult, Recognition, SimulationResult};

use crate::error::ReportError;
use crate::html::{Headline, Report};
use crate::plot::{Chart, Heatmap, LineChart, LineSeries, Rendered, render};
use crate::table::{Cell, Table, Value};

/// A confusion matrix as the paper prints it: a row per classification, a column per object
/// grasped, `ours (paper)` in each cell when the paper's matrix is given.
pub fn confusion_table(
    title: &str,
    c: &Confusion,
    paper: Option<&[Vec<usize>]>,
) -> Result<Table, ReportError> {
    let mut header = vec!["HMM classification".to_string()];
    header.extend(c.classes.iter().map(|n| format!("grasped: {n}")));
    let mut t = Table::new(title, header).with_note(format!(
        "Rows: what the recogniser named; columns: the object grasped; accuracy {:.0}%{}.",
        100.0 * c.accuracy,
        if c.undecided.iter().sum::<usize>() > 0 {
            format!("; no observation yet (counted as wrong): {:?}", c.undecided)
        } else {
            String::new()
        }
    ));
    for (i, row) in c.counts.iter().enumerate() {
        let mut cells = vec![Cell::text(&c.classes[i])];
        for (j, n) in row.iter().enumerate() {
            let p = paper.and_then(|p| p.get(i)).and_then(|r| r.get(j));
            cells.push(Cell::compared(
                Value::Int(*n as i64),
                p.map(|v| Value::Int(*v as i64)),
            ));
        }
        t.push_row(cells)?;
    }
    Ok(t)
}

/// Accuracies of every recogniser at completion and at half completion.
pub fn summary_table(r: &LfdResult) -> Result<Table, ReportError> {
    let mut t = Table::new(
        format!(
            "Paper 004 grasp recognition, {} training and {} test demonstrations a grasp (seed {})",
            r.train_per_grasp, r.test_per_grasp, r.seed
        ),
        [
            "recogniser",
            "classes",
            "at completion",
            "at half completion",
        ],
    )
    .with_note(
        "Faithful: Eq. 1 features, Eq. 2 symbols, five-state left-to-right HMMs, Eq. 3-5. \
         Posture: a multinomial logistic regression on Eq. 1's nine values (beyond the paper). \
         Continuous HMMs: five-state left-to-right HMMs with Gaussian (diagonal) emissions of \
         Eq. 1's nine values, one a grasp, deciding by the likelihood of the reach so far \
         (beyond the paper; settings chosen on seeds 2-4). \
         Combined: the posture recogniser early, the HMMs once they have enough observations \
         (the switch chosen on seeds 2-4). \
         Coarse: the large and small diameter grasps as one class (the paper's future work), \
         either the four-class decisions judged in three classes or three HMMs trained on the \
         merged classes.",
    );
    let pct = |v: f64, paper: Option<f64>| {
        Cell::compared(Value::percent(v, 0), paper.map(|p| Value::percent(p, 0)))
    };
    let combined = format!(
        "combined: posture until the HMMs have {} observations",
        r.combined.switch_observations
    );
    // A recogniser beyond the paper, on the four grasps.
    let improved =
        |name, rec: &Recognition| (name, "4", rec.complete.accuracy, rec.half.accuracy, false);
    let rows: [(&str, &str, f64, f64, bool); 8] = [
        (
            "faithful HMMs",
            "4",
            r.complete_accuracy,
            r.half_accuracy,
            true,
        ),
        improved("continuous HMMs (improved)", &r.continuous),
        improved("posture (improved)", &r.improved),
        improved(combined.as_str(), &r.combined.recognition),
        (
            "faithful HMMs, judged coarse",
            "3",
            r.coarse.faithful_complete,
            r.coarse.faithful_half,
            false,
        ),
        (
            "HMMs trained coarse",
            "3",
            r.coarse.merged.accuracy,
            r.coarse.merged_half.accuracy,
            false,
        ),
        (
            "posture, judged coarse",
            "3",
            r.coarse.posture_complete,
            r.coarse.posture_half,
            false,
        ),
        ("chance", "4", 0.25, 0.25, false),
    ];
    for (name, k, c, h, paper) in rows {
        t.push_row(vec![
            Cell::text(name),
            Cell::text(k),
            pct(c, paper.then_some(r.paper_complete_accuracy)),
            pct(h, paper.then_some(r.paper_half_accuracy)),
        ])?;
    }
    Ok(t)
}

/// The posture mapping's held-out errors, one row a hand.
pub fn mapping_table(r: &LfdResult) -> Result<Table, ReportError> {
    let mut t = Table::new(
        "Paper 004 section VII-B: posture mapping, held-out joint error",
        [
            "hand (scheme)",
            "joints",
            "hidden units",
            "training poses",
            "RMS error (deg)",
            "worst joint (deg)",
            "mean-pose baseline (deg)",
        ],
    )
    .with_note(
        "Nine Eq. 1 inputs, sigmoid hidden and output layers, inputs and targets scaled to \
         [0, 1], back-propagation; the demonstrator's correspondence is a stated rule of the \
         human joint angles, the network sees only the sensors. Errors on held-out poses.",
    );
    for m in &r.mapping {
        let (worst, wname) = m
            .rms_deg
            .iter()
            .zip(&m.joints)
            .fold(
                (0.0, ""),
                |a, (v, n)| if *v > a.0 { (*v, n.as_str()) } else { a },
            );
        t.push_row(vec![
            Cell::text(match m.correspondence {
                Some(c) => format!("{:?}, {} correspondence", m.scheme, c.name()),
                None => format!("{:?}", m.scheme),
            }),
            Cell::int(m.joints.len() as i64),
            Cell::int(m.hidden as i64),
            Cell::int(m.train_samples as i64),
            Cell::real(m.rms_all_deg, 1),
            Cell::text(format!("{worst:.1} ({wname})")),
            Cell::real(m.mean_baseline_rms_deg, 1),
        ])?;
    }
    Ok(t)
}

/// The MuJoCo check of the mapped power grasps (sections VII-B and VIII), one row a scheme,
/// object and posture source, of the run seeded by `seed`.
pub fn simulation_table(seed: u64, sim: &SimulationResult) -> Result<Table, ReportError> {
    let mut t = Table::new(
        format!(
            "Paper 004 sections VII-B and VIII in MuJoCo: held-out power grasps driven on the \
             simulated hands (seed {seed})"
        ),
        [
            "hand (scheme)",
            "object (cylinder)",
            "posture",
            "grasps",
            "closed",
            "fingers on it",
            "fingers ran into each other",
            "neighbours touched",
            "mapped - teacher (deg RMS)",
        ],
    )
    .with_note(
        "Each test demonstration's posture at completion, mapped by the network from the glove's \
         features or by the demonstrator's correspondence from the true human posture (teacher), \
         drives the hand palm up from open at its motors' speeds around a held cylinder lying \
         across the palm (the car: 8 cm, the glass: 6 cm). Closed: every finger touches the \
         cylinder in the last part of the hold (the rig's contact_window_s). Ran into each other: two fingers that are not side by side \
         touched during the move (section VIII's locking); neighbours touched: side contact of \
         adjacent fingers. Barrett correspondences: flexion = a finger's flexion share times \
         140 degrees; contact = a closed power grasp taught as the Barrett closed on its object \
         (first-contact angles measured in the same rig, plus a margin). Rerun: tactus lfd map \
         --seed N.",
    );
    for row in &sim.rows {
        let gap = sim
            .gaps
            .iter()
            .find(|g| {
                g.scheme == row.scheme
                    && g.correspondence == row.correspondence
                    && g.grasp == row.grasp
            })
            .map(|g| g.rms_deg);
        let mapped = row.source == Source::Mapped;
        t.push_row(vec![
            Cell::text(match row.correspondence {
                Some(c) => format!("{} ({:?}, {})", row.hand, row.scheme, c.name()),
                None => format!("{} ({:?})", row.hand, row.scheme),
            }),
            Cell::text(format!(
                "{} ({:.0} mm)",
                row.object,
                2000.0 * row.cylinder.radius
            )),
            Cell::text(row.source.name()),
            Cell::int(row.grasps as i64),
            Cell::percent(row.closed_share, 0),
            Cell::text(format!(
                "{:.1} of {}",
                row.mean_fingers_on_object,
                row.fingers.len()
            )),
            Cell::percent(row.finger_collision_share, 0),
            Cell::percent(row.neighbour_contact_share, 0),
            match (mapped, gap) {
                (true, Some(g)) => Cell::real(g, 1),
                _ => Cell::text(""),
            },
        ])?;
    }
    Ok(t)
}

/// Fig. 6: the smoothed log-likelihood of each grasp model over one car grasp.
pub fn fig6_chart(r: &LfdResult) -> LineChart {
    let f = &r.fig6;
    let series = (0..f.classes.len())
        .map(|j| {
            LineSeries::new(
                f.classes[j].clone(),
                f.times.clone(),
                f.log_smoothed.iter().map(|s| s[j]).collect(),
            )
        })
        .collect();
    LineChart {
        title: format!(
            "Online recognition while the {} is grasped ({})",
            f.grasp.object(),
            f.trial
        ),
        x_label: "time since the reach started [s]".into(),
        y_label: "log W(P_j), Eq. 5".into(),
        series,
        y_range: None,
    }
}

fn confusion_image(title: &str, c: &Confusion) -> Heatmap {
    let k = c.classes.len();
    Heatmap {
        title: format!(
            "{title} (rows: named {}; columns: grasped)",
            c.classes.join(", ")
        ),
        value_label: "demonstrations".into(),
        value_range: Some((
            0.0,
            c.counts.iter().flatten().copied().max().unwrap_or(1) as f64,
        )),
        rows: k,
        cols: k,
        values: c.counts.iter().flatten().map(|v| *v as f64).collect(),
    }
}

/// Renders Fig. 6 and both confusion matrices into `out` (`lfd_fig6`, `lfd_table_i`,
/// `lfd_table_ii`, as SVG and PNG).
pub fn figures(r: &LfdResult, out: &Path) -> Result<Vec<(Rendered, String)>, ReportError> {
    let fig6 = render(&Chart::from(fig6_chart(r)), &out.join("lfd_fig6"))?;
    let image = |title: &str, c: &Confusion, stem: &str| {
        render(&Chart::from(confusion_image(title, c)), &out.join(stem))
    };
    let t1 = image(
        "Table I, at completion",
        &r.complete_confusion,
        "lfd_table_i",
    )?;
    let t2 = image(
        "Table II, at half completion",
        &r.half_confusion,
        "lfd_table_ii",
    )?;
    Ok(vec![
        (
            fig6,
            format!(
                "Paper 004 Fig. 6 analogue: the Gaussian-smoothed likelihood (Eq. 5) of each \
                 grasp model after each observation of one car grasp (completed at {:.2} s); \
                 Eq. 3's sequence length went {}.",
                r.fig6.completion_time,
                r.fig6
                    .seq_len
                    .iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ),
        (t1, "Table I (faithful recogniser) as an image.".into()),
        (t2, "Table II (faithful recogniser) as an image.".into()),
    ])
}

/// Paper 004's section of the demo report.
/// `pictures` are the mapped postures on the robot hands (`tactus_experiments::lfd::demo`).
pub fn section(
    report: &mut Report,
    r: &LfdResult,
    pictures: &Pictures<Series>,
    out: &Path,
) -> Result<(), ReportError> {
    let figures = figures(r, out)?;
    let s = report.section("Paper 004: learning grasps from human demonstration");
    s.paragraph(format!(
        "A simulated person wearing four Nest of Birds sensors (the back of the hand, thumb, \
         index and little finger) reaches for a toy car, a pen, a cup and a glass. The finger \
         sensors' positions in the hand's frame (Eq. 1) become three streams of 27 movement \
         symbols (Eq. 2: 1 cm steps in 26 directions); one five-state left-to-right HMM a grasp \
         is trained on 20 demonstrations, and the online recogniser (Eq. 3 sequence length, \
         Eq. 4 likelihoods, Eq. 5 smoothing) names the grasp after every observation. A grasp \
         emits {:.1} observations on average ({}-{}), and Eq. 3's length at completion is \
         {:.1} on average (the paper: from 3 to about 10).",
        r.observations.mean_per_demonstration,
        r.observations.min_per_demonstration,
        r.observations.max_per_demonstration,
        r.observations.mean_seq_len_at_completion
    ));
    s.command(format!("tactus lfd experiment --seed {} --out DIR", r.seed));
    // The accuracies of the paper, of the faithful recogniser and of the posture recogniser.
    let headline = |figure: &str, paper: f64, faithful: f64, improved: f64| Headline {
        figure: figure.into(),
        paper: Some(Value::percent(paper, 0)),
        faithful: Some(Value::percent(faithful, 0)),
        improved: Some(Value::percent(improved, 0)),
        peer: None,
    };
    s.headline(headline(
        "Paper 004 Table I: grasps recognised at completion",
        r.paper_complete_accuracy,
        r.complete_accuracy,
        r.improved.complete.accuracy,
    ));
    s.headline(headline(
        "Paper 004 Table II: grasps recognised at half completion",
        r.paper_half_accuracy,
        r.half_accuracy,
        r.improved.half.accuracy,
    ));
    s.table(summary_table(r)?);
    s.table(confusion_table(
        "Table I: grasp recognition at completion (ours (paper))",
        &r.complete_confusion,
        Some(&r.paper_table_i),
    )?);
    s.table(confusion_table(
        "Table II: grasp intention recognition at half completion (ours (paper))",
        &r.half_confusion,
        Some(&r.paper_table_ii),
    )?);
    s.table(confusion_table(
        "Posture recogniser (beyond the paper) at half completion",
        &r.improved.half,
        None,
    )?);
    s.table(mapping_table(r)?);
    if let Some(sim) = &r.simulation {
        s.table(simulation_table(r.seed, sim)?);
    }
    for (image, caption) in &figures {
        s.figure(image, caption.clone());
    }
    s.paragraph(
        "The mapped postures on the robot hands: the network's posture for the first held-out \
         demonstration of each power grasp, driven on each scheme's hand with the grasp's \
         cylinder on the palm, drawn where it left the hand, beside the distal pads' counts then \
         (the precision grasps are not simulated).",
    );
    crate::pictures::series(s, pictures, "the mapped postures", out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tactus_experiments::lfd::LfdConfig;
    use tactus_experiments::lfd::pictures::run_pictured;

    #[test]
    fn the_section_has_both_tables_the_headlines_and_the_figures() {
        let cfg = LfdConfig {
            train_per_grasp: 6,
            test_per_grasp: 2,
            ..LfdConfig::default()
        };
        let dir = tempfile::tempdir().unwrap();
        let (r, pictures) = run_pictured(&cfg, 2, dir.path()).unwrap();
        let mut report = Report::new("t");
        section(&mut report, &r, &pictures, dir.path()).unwrap();
        let html = report.to_html(dir.path()).unwrap();
        match &pictures {
            Pictures::Drawn(series) => {
                let shots = &series[0].shots;
                // One mapped posture a hand and power grasp.
                let sim = r.simulation.as_ref().unwrap();
                let mut pairs: Vec<(&str, _)> = sim
                    .rows
                    .iter()
                    .map(|row| (row.hand.as_str(), row.grasp))
                    .collect();
                pairs.sort();
                pairs.dedup();
                assert_eq!(shots.len(), pairs.len());
                for shot in shots {
                    let name = shot.image.file_name().unwrap().to_string_lossy();
                    assert!(shot.image.is_file() && html.contains(&*name), "{name}");
                    assert!(shot.tactile.is_some());
                }
            }
            Pictures::Missing { reason } => {
                assert!(
                    html.contains("No pictures of the mapped postures"),
                    "{reason}"
                );
            }
        }
        let s = &report.sections()[0];
        let titles: Vec<&str> = s.tables().map(|t| t.title()).collect();
        assert!(
            titles.iter().any(|t| t.starts_with("Table I:")),
            "{titles:?}"
        );
        assert!(
            titles.iter().any(|t| t.starts_with("Table II:")),
            "{titles:?}"
        );
        assert!(titles.iter().any(|t| t.contains("in MuJoCo")), "{titles:?}");
        for stem in ["lfd_fig6", "lfd_table_i", "lfd_table_ii"] {
            assert!(dir.path().join(format!("{stem}.png")).exists());
        }
        let html = report.to_html(dir.path()).unwrap();
        assert!(html.contains("grasps recognised at half completion"));
    }
}
