//! Times paper 001's model-selection grid on a CSV table written by
//! `bench/peers/sklearn_klr_grid.py`: every numeric column but `stable` and `fold` is a feature,
//! `stable` is "yes"/"no", `fold` numbers the test fold of each row (so the folds are the peer
//! script's). The grid is `StabilityParams`' default (10 sigma_t x 6 c, 600 fits), run by
//! [`cross_validate_in`] exactly as `tactus stability cv` runs it on a table (per-fold
//! standardisation, warm starts along c, folds in parallel on rayon's pool: set
//! `RAYON_NUM_THREADS`).
//!
//! `cargo run --release -p tactus-grasp --example klr_grid -- /tmp/klr_grid.csv`
use std::path::PathBuf;
use std::time::Instant;

use tactus_grasp::stability::{Dataset, StabilityParams, cross_validate_in};
use tactus_io::csv::read_table;
use tactus_learn::validate::Fold;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path: PathBuf = std::env::args()
        .nth(1)
        .ok_or("usage: klr_grid TABLE.csv")?
        .into();
    let table = read_table(&path)?;
    let label = table.column_index("stable")?;
    let fold_col = table.numeric_index("fold")?;
    let features: Vec<usize> = (0..table.columns().len())
        .filter(|&j| {
            j != label && j != fold_col && table.numeric_index(&table.columns()[j]).is_ok()
        })
        .collect();
    let mut columns: Vec<String> = features
        .iter()
        .map(|&j| table.columns()[j].clone())
        .collect();
    columns.push("stable".into());
    let mut rows = Vec::with_capacity(table.rows().len());
    let mut fold_of = Vec::with_capacity(table.rows().len());
    for (row, fields) in table.rows().iter().zip(table.fields()) {
        let mut r: Vec<f64> = features.iter().map(|&j| row[j]).collect();
        r.push(f64::from(u8::from(fields[label] == "yes")));
        rows.push(r);
        fold_of.push(row[fold_col] as usize);
    }
    let k = fold_of.iter().max().map_or(0, |m| m + 1);
    let folds: Vec<Fold> = (0..k)
        .map(|f| Fold {
            train: (0..fold_of.len()).filter(|&i| fold_of[i] != f).collect(),
            test: (0..fold_of.len()).filter(|&i| fold_of[i] == f).collect(),
        })
        .collect();
    let name = path.display().to_string();
    let data = Dataset::from_table(&name, &columns, &rows, "stable", &columns[..features.len()])?;
    let params = StabilityParams::default();
    let start = Instant::now();
    let cv = cross_validate_in(&data, &folds, &params)?;
    let wall = start.elapsed().as_secs_f64();
    let (point, score) = cv.best();
    println!(
        "  grid of {} points x {} folds on {} rows, {} features: {wall:.2} s wall, \
         RAYON_NUM_THREADS={}",
        cv.search.points.len(),
        folds.len(),
        data.y.len(),
        features.len(),
        std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "unset (one a core)".into())
    );
    println!(
        "  best {point}: {:.1}% (pooled accuracy), log loss {:.4}",
        100.0 * score.pooled.accuracy,
        score.pooled.log_loss
    );
    Ok(())
}
