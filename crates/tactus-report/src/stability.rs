//! Paper 001's results for reading: Table I and the box edge beside the paper's rates, the
//! learning curves of Fig. 6, the calibration of `P(stable)` (Brier scores, reliability
//! diagrams: how far a robot that acts on the probability can trust it) and the cross-object
//! model; and the demo's section that gathers them.
use std::path::Path;

use tactus_experiments::stability::cross_object::CrossObjectStudy;
use tactus_experiments::stability::study::{Curve, ObjectStudy, PooledStudy, best_baseline};
use tactus_experiments::stability::{StabilityResults, paper_edge_rate, paper_rate, variant_key};
use tactus_grasp::stability::{GridPoint, Selection, Variant};
use tactus_learn::validate::CvScore;

use crate::error::ReportError;
use crate::html::{Headline, Report};
use crate::plot::{Chart, LineChart, LineSeries, ReliabilityCurve, ReliabilityDiagram, render};
use crate::table::{Cell, Table, Value};

fn point_text(p: &GridPoint) -> String {
    let mut parts = Vec::new();
    if let Some(s) = p.sigma_t {
        parts.push(format!("σt {s}"));
    }
    if let Some(s) = p.sigma_a {
        parts.push(format!("σa {:.0}°", s.to_degrees()));
    }
    parts.push(format!("c {}", p.c));
    parts.join(", ")
}

/// What the two KLR columns of [`rates_table`] are.
pub const RATES_NOTE: &str = "KLR, best grid point: paper 001's figure, the highest pooled \
     accuracy over the grid, the point picked on the test folds themselves (optimistic). KLR, \
     nested CV: the grid search repeated on each outer fold's training part alone (its own \
     stratified inner folds), the point it picks trained there and scored on the outer test \
     part, in the same outer folds; the points picked may differ from fold to fold.";

/// Table I's layout for some object studies: a row per object and variant with KLR's rate
/// beside the paper's (`paper(object, variant)`), KLR's nested estimate, the baselines' rates
/// in the same folds, and the grid point chosen.
pub fn rates_table(
    title: &str,
    studies: &[ObjectStudy],
    paper: &dyn Fn(&str, Variant) -> Option<f64>,
) -> Result<Table, ReportError> {
    let mut t = Table::new(
        title,
        [
            "object",
            "grasps",
            "features",
            "KLR, best grid point",
            "KLR, nested CV",
            "majority",
            "logistic",
            "kNN",
            "RBF SVM",
            "KLR grid point",
        ],
    );
    for s in studies {
        for v in &s.variants {
            let (point, _) = v.cv.best();
            t.push_row(vec![
                Cell::text(&s.object),
                Cell::text(format!("{} ({} stable)", s.n, s.n_stable)),
                Cell::text(v.variant.label()),
                Cell::compared(
                    Value::percent(v.accuracy(), 1),
                    paper(&s.object, v.variant).map(|p| Value::percent(p, 0)),
                ),
                Cell::percent(v.nested_accuracy(), 1),
                Cell::percent(v.baselines.majority.pooled.accuracy, 1),
                Cell::percent(v.baselines.logistic.best().1.pooled.accuracy, 1),
                Cell::percent(v.baselines.knn.best().1.pooled.accuracy, 1),
                Cell::percent(v.baselines.svm.best().1.pooled.accuracy, 1),
                Cell::text(point_text(point)),
            ])?;
        }
    }
    Ok(t.with_note(RATES_NOTE))
}

/// How far the nested estimate falls below the best grid point's, over every object and
/// variant of `studies`: the mean gap in points, and the largest, as a sentence.
pub fn nested_gap(studies: &[ObjectStudy]) -> Option<String> {
    let gaps: Vec<(String, f64)> = studies
        .iter()
        .flat_map(|s| {
            s.variants.iter().map(move |v| {
                (
                    format!("{}, {}", s.object, variant_key(v.variant)),
                    100.0 * (v.accuracy() - v.nested_accuracy()),
                )
            })
        })
        .collect();
    let (worst, largest) = gaps
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(w, g)| (w.clone(), *g))?;
    let mean = gaps.iter().map(|(_, g)| g).sum::<f64>() / gaps.len() as f64;
    Some(format!(
        "Nested CV against the best grid point: {mean:.1} points lower on average over the {} \
         rows (largest gap {largest:.1} points, {worst}); the gap is the optimism of picking \
         the grid point on the test folds.",
        gaps.len()
    ))
}

/// The pooled study: a row per variant, stratified folds beside leave-one-object-out ones
/// (best grid point and nested), the best baseline in the leave-one-object-out folds and the
/// points the nested search picked.
pub fn pooled_table(p: &PooledStudy) -> Result<Table, ReportError> {
    let stratified = format!("{}-fold stratified, best grid point", p.stratified_folds);
    let mut t = Table::new(
        format!(
            "Paper 001's objects pooled ({}; {} grasps, {} stable): seen objects against an \
             object never seen",
            p.objects.join(", "),
            p.n,
            p.n_stable
        ),
        [
            "features",
            stratified.as_str(),
            "leave-one-object-out, best grid point",
            "leave-one-object-out, nested CV",
            "majority class, leave-one-object-out",
            "best baseline, leave-one-object-out",
            "grid points picked (nested)",
        ],
    );
    for v in &p.variants {
        let (name, acc) = best_baseline(&v.grouped_baselines);
        let picks: Vec<String> = v.grouped_nested.chosen.iter().map(point_text).collect();
        t.push_row(vec![
            Cell::text(v.variant.label()),
            Cell::percent(v.stratified.best().1.pooled.accuracy, 1),
            Cell::percent(v.grouped.best().1.pooled.accuracy, 1),
            Cell::percent(v.grouped_nested.pooled.accuracy, 1),
            Cell::percent(v.grouped_baselines.majority.pooled.accuracy, 1),
            Cell::text(format!("{name}: {:.1}%", 100.0 * acc)),
            Cell::text(picks.join("; ")),
        ])?;
    }
    Ok(t.with_note(
        "Stratified: every object in every training set (paper 001's protocol on the pooled \
         grasps). Leave-one-object-out: each fold tests on one object's grasps, trained on the \
         others'; best grid point as in paper 001 (picked on the held-out objects), nested with \
         the grid search inside each outer fold, itself leave-one-object-out over the objects \
         left. The majority class is the training objects' more frequent outcome: below 50% \
         when the held-out object's stable share lies on the other side of one half. Pose is \
         object-relative, so its kernel compares poses on different objects.",
    ))
}

/// Plain sentences on how KLR compares with the paper and with the baselines, for the report.
pub fn verdicts(
    studies: &[ObjectStudy],
    paper: &dyn Fn(&str, Variant) -> Option<f64>,
) -> Vec<String> {
    let mut out = Vec::new();
    for s in studies {
        for v in &s.variants {
            let ours = v.accuracy();
            let mut line = format!(
                "{}, {}: KLR {:.1}%",
                s.object,
                v.variant.label(),
                100.0 * ours
            );
            if let Some(p) = paper(&s.object, v.variant) {
                let diff = 100.0 * (ours - p);
                line.push_str(&if diff.abs() < 0.05 {
                    format!(", equal to the paper's {:.0}%", 100.0 * p)
                } else if diff > 0.0 {
                    format!(", {diff:.1} points above the paper's {:.0}%", 100.0 * p)
                } else {
                    format!(", {:.1} points below the paper's {:.0}%", -diff, 100.0 * p)
                });
            }
            let (name, b) = v.best_baseline();
            let margin = 100.0 * (ours - b);
            line.push_str(&if margin > 0.0 {
                format!(
                    "; KLR wins over the best baseline ({name}, {:.1}%) by {margin:.1} points.",
                    100.0 * b
                )
            } else if margin == 0.0 {
                format!("; the best baseline ({name}) ties with it.")
            } else {
                format!(
                    "; KLR loses to {name} ({:.1}%) by {:.1} points.",
                    100.0 * b,
                    -margin
                )
            });
            out.push(line);
        }
    }
    out
}

/// Fig. 6 for one object: mean accuracy against the share of the data, one standard
/// deviation shaded, a line per variant.
pub fn curve_chart(object: &str, curves: &[Curve]) -> LineChart {
    LineChart {
        title: format!("Fig. 6: {object}, accuracy against the amount of data"),
        x_label: "share of the collected grasps (%)".into(),
        y_label: "10-fold CV accuracy".into(),
        series: curves
            .iter()
            .map(|c| {
                LineSeries::with_std(
                    c.variant.label(),
                    c.points.iter().map(|p| 100.0 * p.fraction).collect(),
                    c.points.iter().map(|p| p.mean).collect(),
                    c.points.iter().map(|p| p.std).collect(),
                )
            })
            .collect(),
        y_range: Some((0.0, 1.0)),
    }
}

/// The curves' numbers as a table: mean and standard deviation per fraction and variant.
pub fn curve_table(object: &str, curves: &[Curve]) -> Result<Table, ReportError> {
    let mut header = vec!["share".to_string(), "grasps".to_string()];
    header.extend(curves.iter().map(|c| variant_key(c.variant).to_string()));
    let mut t = Table::new(format!("Fig. 6 ({object}): accuracy, mean ± std"), header);
    let Some(first) = curves.first() else {
        return Ok(t);
    };
    for (i, p) in first.points.iter().enumerate() {
        let mut row = vec![Cell::percent(p.fraction, 0), Cell::int(p.n as i64)];
        row.extend(
            curves
                .iter()
                .map(|c| Cell::mean_std(c.points[i].mean, c.points[i].std, 3)),
        );
        t.push_row(row)?;
    }
    Ok(t)
}

/// Brier scores of KLR (at its Table I grid point) and of the baselines (at theirs), in the
/// same folds, with KLR's expected calibration error. Lower is better for all of them; the
/// majority class's Brier is what a model that ignores the features scores.
pub fn brier_table(title: &str, studies: &[ObjectStudy]) -> Result<Table, ReportError> {
    let mut t = Table::new(
        title,
        [
            "object",
            "features",
            "KLR Brier",
            "KLR ECE",
            "KLR log loss",
            "logistic Brier",
            "kNN Brier",
            "RBF SVM Brier",
            "majority Brier",
        ],
    );
    for s in studies {
        for v in &s.variants {
            let klr: &CvScore = v.cv.best().1;
            t.push_row(vec![
                Cell::text(&s.object),
                Cell::text(v.variant.label()),
                Cell::real(klr.pooled.brier, 3),
                Cell::real(v.cv.expected_calibration_error, 3),
                Cell::real(klr.pooled.log_loss, 3),
                Cell::real(v.baselines.logistic.best().1.pooled.brier, 3),
                Cell::real(v.baselines.knn.best().1.pooled.brier, 3),
                Cell::real(v.baselines.svm.best().1.pooled.brier, 3),
                Cell::real(v.baselines.majority.pooled.brier, 3),
            ])?;
        }
    }
    Ok(t.with_note(
        "Brier = mean (p - y)^2 of the pooled out-of-fold probabilities; ECE = count-weighted \
         mean |observed - predicted| over equal-width probability bins.",
    ))
}

/// Paper 001's selection (most accurate grid point) beside selection by lowest log loss, from
/// the same cross-validated scores (no refit): what a robot that acts on `P(stable)` gains in
/// Brier score, and pays in accuracy, by choosing for probabilities.
pub fn selection_table(title: &str, studies: &[ObjectStudy]) -> Result<Table, ReportError> {
    let mut t = Table::new(
        title,
        [
            "object",
            "features",
            "accuracy (by accuracy)",
            "Brier (by accuracy)",
            "accuracy (by log loss)",
            "Brier (by log loss)",
            "grid point (by log loss)",
        ],
    );
    for s in studies {
        for v in &s.variants {
            let search = &v.cv.search;
            let by_acc = v.cv.best().1;
            let i = Selection::LogLoss
                .pick(&search.scores)
                .ok_or_else(|| ReportError::Table {
                    table: title.into(),
                    reason: format!("{}: an empty grid", s.object),
                })?;
            let by_ll = &search.scores[i];
            t.push_row(vec![
                Cell::text(&s.object),
                Cell::text(v.variant.label()),
                Cell::percent(by_acc.pooled.accuracy, 1),
                Cell::real(by_acc.pooled.brier, 3),
                Cell::percent(by_ll.pooled.accuracy, 1),
                Cell::real(by_ll.pooled.brier, 3),
                Cell::text(search.points[i].to_string()),
            ])?;
        }
    }
    Ok(t)
}

/// The reliability diagram of one object: a curve per variant, from KLR's out-of-fold
/// probabilities at its Table I grid point, in `bins` equal-width bins.
pub fn reliability_chart(
    study: &ObjectStudy,
    bins: usize,
) -> Result<ReliabilityDiagram, ReportError> {
    let curves = study
        .variants
        .iter()
        .map(|v| {
            ReliabilityCurve::from_predictions(
                format!("KLR, {}", variant_key(v.variant)),
                &v.cv.best_probabilities,
                &study.labels,
                bins,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut d = ReliabilityDiagram::new(
        format!(
            "{}: reliability of P(stable), 10-fold out-of-fold",
            study.object
        ),
        curves,
    );
    d.x_label = "predicted P(stable grasp)".into();
    Ok(d)
}

/// The study as a table: a row per model, accuracy and Brier on the novel grasps, accuracy per
/// novel object, and the leave-one-object-out accuracy that chose it.
pub fn cross_object_table(study: &CrossObjectStudy) -> Result<Table, ReportError> {
    let mut header = vec![
        "model".to_string(),
        "held-out-object CV".to_string(),
        "novel accuracy".to_string(),
        "novel Brier".to_string(),
    ];
    header.extend(study.novel.iter().cloned());
    header.push("setting".into());
    let mut t = Table::new(
        format!(
            "One model for the catalog ({}): trained on {} ({} grasps), tested on the novel {} \
             ({} grasps, {} stable)",
            study.variant.label(),
            study.training.join(", "),
            study.n_train,
            study.novel.join(", "),
            study.n_novel,
            study.novel_stable
        ),
        header,
    );
    for s in &study.scores {
        let mut row = vec![
            Cell::text(&s.model),
            Cell::percent(s.held_out_object_accuracy, 1),
            Cell::percent(s.novel.accuracy, 1),
            Cell::real(s.novel.brier, 3),
        ];
        row.extend(s.per_object.iter().map(|&a| {
            if a.is_nan() {
                Cell::missing()
            } else {
                Cell::percent(a, 0)
            }
        }));
        row.push(Cell::text(&s.setting));
        t.push_row(row)?;
    }
    Ok(t)
}

/// Paper 001's section of the demo report: every table and figure of `r`, the figures written
/// into `out`.
pub fn section(report: &mut Report, r: &StabilityResults, out: &Path) -> Result<(), ReportError> {
    let model = &r.params.model;
    let s = report.section("Paper 001: grasp stability from touch and pose (KLR)");
    s.paragraph(format!(
        "Kernel logistic regression (Eq. 3, 4) with the product kernel of Eq. 6 to 9 on the six \
         pads' image moments (Eq. 1), the tracked object-relative hand pose and the approach \
         angle. {}-fold stratified cross-validation (seed {}) over sigma_t in {:?} and c in \
         {:?}; the baselines are scored in the same folds. The rate in brackets is the paper's. \
         Beside paper 001's figure (the best grid point's accuracy, the headline), each row \
         gives the nested-CV accuracy (the whole grid searched again in {} inner folds of each \
         outer fold's training part); and the objects' grasps pooled are scored with whole \
         objects held out.",
        model.folds, model.seed, model.sigma_t, model.c, model.folds
    ));
    for study in r.all_studies() {
        let Some(both) = study.variant(Variant::TactilePose) else {
            continue;
        };
        let paper = if study.object == "box" {
            paper_edge_rate(Variant::TactilePose)
        } else {
            paper_rate(&study.object, Variant::TactilePose)
        };
        let (name, peer) = both.best_baseline();
        s.headline(Headline {
            figure: format!(
                "{}, {}: KLR on touch and pose, 10-fold CV",
                if study.object == "box" {
                    "IV-B box edge"
                } else {
                    "Table I"
                },
                study.object
            ),
            paper: paper.map(|p| Value::percent(p, 0)),
            faithful: Some(Value::percent(both.accuracy(), 1)),
            improved: None,
            peer: Some((name, Value::percent(peer, 1))),
        });
    }
    if let Some(klr) = r.cross_object.scores.first() {
        // The best baseline: neither KLR model nor the majority class.
        let peer = r
            .cross_object
            .scores
            .iter()
            .filter(|s| !s.model.starts_with("KLR") && s.model != "majority class")
            .max_by(|a, b| a.novel.accuracy.total_cmp(&b.novel.accuracy));
        s.headline(Headline {
            figure: "One model, paper 002's novel objects (never seen)".into(),
            paper: None,
            faithful: None,
            improved: Some(Value::percent(klr.novel.accuracy, 1)),
            peer: peer.map(|p| (p.model.clone(), Value::percent(p.novel.accuracy, 1))),
        });
    }
    for study in &r.studies {
        s.command(format!(
            "tactus stability cv --data grasps_001.parquet --object {} --variant both --seed {}",
            study.object, model.seed
        ));
    }
    s.table(rates_table(
        "Table I: correct classification rates, 10-fold CV (IV-A)",
        &r.studies,
        &paper_rate,
    )?);
    s.table(rates_table(
        "IV-B: the box's top edge, middle to extremity",
        std::slice::from_ref(&r.edge),
        &|_, v| paper_edge_rate(v),
    )?);
    let all: Vec<ObjectStudy> = r.all_studies().into_iter().cloned().collect();
    if let Some(line) = nested_gap(&all) {
        s.paragraph(line);
    }
    s.table(pooled_table(&r.pooled)?);
    for line in verdicts(&all, &|o, v| {
        paper_rate(o, v).or_else(|| (o == "box").then(|| paper_edge_rate(v)).flatten())
    }) {
        s.paragraph(line);
    }
    for (study, curves) in r.studies.iter().zip(&r.curves) {
        let chart = Chart::from(curve_chart(&study.object, curves));
        let image = render(
            &chart,
            &out.join(format!("stability_fig6_{}", study.object)),
        )?;
        s.figure(
            &image,
            format!(
                "Fig. 6 ({}): mean accuracy of {} repeated 10-fold cross-validations at Table \
                 I's grid point, one standard deviation shaded.",
                study.object, r.params.curve.repeats
            ),
        );
        s.table(curve_table(&study.object, curves)?);
        if let Some(skipped) = curves.first().map(|c| &c.skipped_fractions)
            && !skipped.is_empty()
        {
            s.paragraph(format!(
                "Fractions {skipped:?} hold fewer grasps than folds and were left out."
            ));
        }
    }
    s.table(brier_table(
        "Calibration of P(stable) (beyond the paper)",
        &all,
    )?);
    s.table(selection_table(
        "Choosing the grid point for probabilities: accuracy (paper) vs log loss",
        &all,
    )?);
    for study in &all {
        let chart = Chart::from(reliability_chart(study, model.reliability_bins)?);
        let image = render(
            &chart,
            &out.join(format!("stability_reliability_{}", study.object)),
        )?;
        s.figure(
            &image,
            format!(
                "Reliability of KLR's out-of-fold P(stable), {}.",
                study.object
            ),
        );
    }
    s.paragraph(
        "Beyond the paper: one model for several objects. The kernel gains an object block \
         (one-hot identity of the training objects, standardised size and mass); model \
         selection is leave-one-object-out on paper 002's training objects, and the score is \
         on paper 002's novel objects, which no model saw.",
    );
    s.table(cross_object_table(&r.cross_object)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use tactus_experiments::stability::testdata::small_study;

    #[test]
    fn rates_table_and_verdicts_compare_with_the_paper() {
        let (_, s) = small_study();
        let paper = |_: &str, v: Variant| (v == Variant::Pose).then_some(0.9);
        let t = rates_table("Table I", std::slice::from_ref(&s), &paper).unwrap();
        assert_eq!(t.rows().len(), 3);
        let both = s.variant(Variant::TactilePose).unwrap();
        let shown = t.to_terminal();
        assert!(
            shown.contains(&format!("{:.1}%", 100.0 * both.accuracy())),
            "{shown}"
        );
        let lines = verdicts(std::slice::from_ref(&s), &paper);
        assert_eq!(lines.len(), 3);
        assert!(lines[1].contains("paper's 90%"), "{}", lines[1]);
        assert!(lines.iter().all(|l| l.contains("KLR")));
    }

    #[test]
    fn brier_table_and_reliability_diagram() {
        let (_, s) = small_study();
        let t = brier_table("calibration", std::slice::from_ref(&s)).unwrap();
        assert_eq!(t.rows().len(), 3);
        let t = selection_table("selection", std::slice::from_ref(&s)).unwrap();
        assert_eq!(t.rows().len(), 3);
        let d = reliability_chart(&s, 10).unwrap();
        assert_eq!(d.curves.len(), 3);
        let counted: u64 = d.curves[0].bins.iter().map(|b| b.count).sum();
        assert_eq!(counted, 60);
        let dir = tempfile::tempdir().unwrap();
        let r = render(&Chart::from(d), &dir.path().join("rel")).unwrap();
        assert!(r.svg.exists());
    }
}
