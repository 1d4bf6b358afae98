//! What every paper's demo section shares: where to write, the seed, the catalog, progress, and
//! the datasets (collected once, reused by every section that needs them).
use std::path::{Path, PathBuf};

use tactus_io::dataset::Dataset;
use tactus_sim::Catalog;
use tactus_sim::collect::{CollectionParams, Protocol};
use tactus_sim::trial::TrialConfig;

use crate::collection::{CollectionReport, collect_dataset};
use crate::error::ExperimentError;
use crate::progress::Progress;

/// How much work a run does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Budget {
    /// A few minutes on 2 cores: the demo.
    Reduced,
    /// The papers' own sizes.
    Full,
}

/// The context of one demo (or full) run.
pub struct DemoContext<'a> {
    /// Directory for datasets, plots and the report.
    pub out: PathBuf,
    /// Seed of every collection and experiment.
    pub seed: u64,
    pub catalog: &'a Catalog,
    pub progress: &'a dyn Progress,
    pub budget: Budget,
    /// Where remarks go (a dataset set aside, a file written).
    pub note: &'a dyn Fn(&str),
}

impl DemoContext<'_> {
    /// A file in the output directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }

    /// The exploration parameters every demo collection of `hand` uses.
    pub fn params(&self, hand: &str, protocol: Protocol) -> CollectionParams {
        CollectionParams {
            hand: hand.into(),
            seed: self.seed,
            protocol,
            trial: TrialConfig::default(),
            shard: None,
        }
    }

    /// The dataset `name` (a Parquet file in the output directory): collected, resumed or
    /// reused, as the file's content requires.
    pub fn dataset(
        &self,
        name: &str,
        params: &CollectionParams,
        counts: &[(String, usize)],
    ) -> Result<(Dataset, CollectionReport), ExperimentError> {
        let path = self.path(name);
        ensure_dir(&self.out)?;
        match collect_dataset(self.catalog, params, counts, &path, self.progress) {
            // Made by an older world (an edited object, a newer protocol): the demo keeps the
            // old file beside, under another name, and collects afresh.
            Err(ExperimentError::File(tactus_io::IoError::Incompatible { path: old, why })) => {
                let kept = set_aside(&path)?;
                (self.note)(&format!(
                    "{}: {why}; kept as {} and collecting afresh",
                    old.display(),
                    kept.display()
                ));
                collect_dataset(self.catalog, params, counts, &path, self.progress)
            }
            other => other,
        }
    }
}

/// Renames `path` and its part files to the first free `<name>.stale-N`.
fn set_aside(path: &Path) -> Result<PathBuf, ExperimentError> {
    let parts = tactus_io::dataset::part_dir(path);
    let mut n = 1;
    let stale = |p: &Path, n: usize| {
        let mut name = p.file_name().unwrap_or_default().to_os_string();
        name.push(format!(".stale-{n}"));
        p.with_file_name(name)
    };
    while stale(path, n).exists() || stale(&parts, n).exists() {
        n += 1;
    }
    for p in [path, parts.as_path()] {
        if p.exists() {
            std::fs::rename(p, stale(p, n)).map_err(|e| ExperimentError::io(p, e))?;
        }
    }
    Ok(stale(path, n))
}

fn ensure_dir(dir: &Path) -> Result<(), ExperimentError> {
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stale_dataset_is_kept_under_a_free_name() {
        let dir = std::env::temp_dir().join(format!("tactus-demo-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("grasps.parquet");
        let parts = tactus_io::dataset::part_dir(&file);
        for round in 1..=2 {
            std::fs::write(&file, format!("old {round}")).unwrap();
            std::fs::create_dir_all(&parts).unwrap();
            let kept = set_aside(&file).unwrap();
            assert_eq!(kept, dir.join(format!("grasps.parquet.stale-{round}")));
            assert_eq!(
                std::fs::read_to_string(&kept).unwrap(),
                format!("old {round}")
            );
            assert!(!file.exists() && !parts.exists());
            assert!(
                dir.join(format!("grasps.parquet.parts.stale-{round}"))
                    .is_dir()
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
