//! Paper 000's results for reading: Table I (in-hand and manipulation success per tool, with
//! Wilson intervals, the paper's rates beside), the terms that survived selection and the state
//! accuracy, for the faithful model and each variant run on the same trials.
use std::path::Path;

use tactus_experiments::pictures::{Pictures, Series};
use tactus_experiments::reflex::{ReflexResult, ToolResult, VariantResult};

use crate::error::ReportError;
use crate::html::{Headline, Report};
use crate::table::{Cell, Table, Value};

fn ci(c: [f64; 2]) -> Cell {
    Cell::text(format!("{:.2}-{:.2}", c[0], c[1]))
}

/// Table I of one variant: a row per tool, then the total and the practical total (without the
/// air can and the selfie stick).
pub fn table_i(title: &str, v: &VariantResult) -> Result<Table, ReportError> {
    let mut t = Table::new(
        title,
        [
            "tool",
            "trials",
            "in hand",
            "in hand 95% CI",
            "manipulation",
            "manipulation 95% CI",
            "secure within budget",
            "mean moves",
            "physics failures",
        ],
    )
    .with_note(
        "In hand: the tool came out of the holster with the hand and its grasp point moved less \
         than 5 cm. Manipulation: it also held a 20 N pull along each world axis, both ways \
         (moving less than 2 cm in the palm). Intervals are 95% Wilson intervals; the paper's \
         figures are from 6 trials per tool. Practical: without the air can and the selfie \
         stick, as in the paper.",
    );
    let paper = |r: &ToolResult, f: fn(&tactus_experiments::reflex::Rates) -> f64| {
        r.paper.as_ref().map(|p| Value::percent(f(p), 0))
    };
    for (tool, r) in &v.tools {
        t.push_row(vec![
            Cell::text(tool),
            Cell::int(r.trials as i64),
            Cell::compared(Value::percent(r.in_hand, 0), paper(r, |p| p.in_hand)),
            ci(r.in_hand_ci),
            Cell::compared(
                Value::percent(r.manipulation, 0),
                paper(r, |p| p.manipulation),
            ),
            ci(r.manipulation_ci),
            Cell::percent(r.secure_within_budget, 0),
            Cell::real(r.mean_moves, 1),
            Cell::int(r.unstable as i64),
        ])?;
    }
    Ok(t)
}

/// The totals of every variant beside the paper's.
pub fn totals_table(r: &ReflexResult) -> Result<Table, ReportError> {
    let mut t = Table::new(
        format!(
            "Paper 000 Table I totals, {} trials per tool (seed {})",
            r.trials_per_tool, r.seed
        ),
        [
            "model",
            "state accuracy",
            "in hand",
            "manipulation",
            "practical in hand",
            "practical manipulation",
            "terms kept (p < 0.01)",
        ],
    );
    let row = |name: &str, v: &VariantResult, paper: bool| -> Vec<Cell> {
        let cmp = |ours: f64, p: f64| {
            Cell::compared(Value::percent(ours, 0), paper.then(|| Value::percent(p, 0)))
        };
        vec![
            Cell::text(name),
            cmp(v.state_accuracy, r.paper_state_accuracy),
            cmp(v.total.in_hand, r.paper_total.in_hand),
            cmp(v.total.manipulation, r.paper_total.manipulation),
            cmp(v.practical_total.in_hand, r.paper_practical_total.in_hand),
            cmp(
                v.practical_total.manipulation,
                r.paper_practical_total.manipulation,
            ),
            Cell::text(v.terms.join(", ")),
        ]
    };
    for (name, v) in &r.variants {
        t.push_row(row(name, v, name == "faithful"))?;
    }
    Ok(t)
}

/// Paper 000's section of the demo report.
/// `pictures` are one servo trial's steps (`tactus_experiments::reflex::demo_pictures`), their
/// heat maps written into `out`.
pub fn section(
    report: &mut Report,
    r: &ReflexResult,
    pictures: &Pictures<Series>,
    out: &Path,
) -> Result<(), ReportError> {
    let s = report.section("Paper 000: the grasp reflex (one-shot tactile servoing on tools)");
    s.paragraph(format!(
        "An Ability-like hand takes a tool from a holster on the robot's hip, reads its joints, \
         classifies where it is relative to a secure grasp (no contact, too far, too close, too \
         high, too low, too forward, too backward, secure) by multinomial logistic regression \
         on the joint distances to the tool's reference configuration (section IV), and moves \
         3 cm the way the state says (Eq. 3) until P(secure) exceeds p*. The model is trained \
         once on the drill; each other tool gets one reference grasp. The paper's surviving \
         terms are {}; ours are listed per model.",
        r.paper_terms.join(" and ")
    ));
    let others: Vec<&str> = r
        .variants
        .keys()
        .map(String::as_str)
        .filter(|n| *n != "faithful")
        .collect();
    s.command(format!(
        "tactus reflex experiment --trials {} --seed {} --variants faithful{}{} --out DIR",
        r.trials_per_tool,
        r.seed,
        if others.is_empty() { "" } else { "," },
        others.join(",")
    ));
    let practical = |v: &VariantResult| Value::percent(v.practical_total.manipulation, 0);
    // The headline's improved figure is the recommended configuration (chosen on other seeds)
    // when it ran, otherwise the best of the variants that did.
    let best = r.variants.get_key_value("improved").or_else(|| {
        r.variants
            .iter()
            .filter(|(n, _)| n.as_str() != "faithful")
            .max_by(|a, b| {
                a.1.practical_total
                    .manipulation
                    .total_cmp(&b.1.practical_total.manipulation)
            })
    });
    if let Some(f) = r.variants.get("faithful") {
        s.headline(Headline {
            figure: format!(
                "Table I, practical manipulation success ({} trials a tool{})",
                r.trials_per_tool,
                best.map_or(String::new(), |(n, _)| format!("; improved: {n}"))
            ),
            paper: Some(Value::percent(r.paper_practical_total.manipulation, 0)),
            faithful: Some(practical(f)),
            improved: best.map(|(_, v)| practical(v)),
            peer: None,
        });
        s.headline(Headline {
            figure: "Reflex state accuracy on held-out placements".into(),
            paper: Some(Value::percent(r.paper_state_accuracy, 0)),
            faithful: Some(Value::percent(f.state_accuracy, 1)),
            improved: best.map(|(_, v)| Value::percent(v.state_accuracy, 1)),
            peer: None,
        });
    }
    s.table(totals_table(r)?);
    for (name, v) in &r.variants {
        s.table(table_i(
            &format!(
                "Table I, {name} model, trained on {}",
                v.training_tools.join(", ")
            ),
            v,
        )?);
    }
    s.paragraph(
        "One servo trial of the faithful model drawn again step by step (its guess and noise are \
         seeded): each grasp as the model read it, with the state it inferred and the move it \
         made, beside the fingertip pressure sensors' counts of that reading.",
    );
    crate::pictures::series(s, pictures, "the reflex's steps", out)
}
