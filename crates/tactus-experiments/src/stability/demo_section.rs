//! Paper 001's experiments of `tactus demo`: Table I, the box edge, the baselines, Fig. 6,
//! calibration and the cross-object model, on the datasets the world section collected.
use serde::Serialize;
use tactus_core::GraspRecord;
use tactus_grasp::stability::Variant;
use tactus_io::dataset;

use super::ExperimentParams;
use super::cross_object::{self, CrossObjectStudy};
use super::study::{Curve, ObjectStudy, PooledStudy, learning_curves, pooled_study, study_object};
use crate::demo::DemoContext;
use crate::error::ExperimentError;
use crate::world::{
    FILE_001, FILE_001_EDGE, FILE_002, PAPER_001, PAPER_002_NOVEL, PAPER_002_TRAINING,
};

/// What paper 001's demo section found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityResults {
    /// The grids, folds and repeats every study used.
    pub params: ExperimentParams,
    /// Table I: one study per object of paper 001 IV-A.
    pub studies: Vec<ObjectStudy>,
    /// IV-B: the box's top edge.
    pub edge: ObjectStudy,
    /// Beyond the paper: IV-A's and IV-B's grasps in one data set, stratified folds beside
    /// leave-one-object-out ones.
    pub pooled: PooledStudy,
    /// Fig. 6: the learning curves of each of `studies`, in the same order.
    pub curves: Vec<Vec<Curve>>,
    /// Beyond the paper: one model for paper 002's objects, scored on its novel ones.
    pub cross_object: CrossObjectStudy,
}

impl StabilityResults {
    /// Table I's studies and the edge's, in that order.
    pub fn all_studies(&self) -> Vec<&ObjectStudy> {
        self.studies.iter().chain([&self.edge]).collect()
    }
}

fn records(ctx: &DemoContext, file: &str) -> Result<Vec<GraspRecord>, ExperimentError> {
    Ok(dataset::read(&ctx.path(file))?.records)
}

pub(crate) fn names(list: &[(&str, usize)]) -> Vec<String> {
    list.iter().map(|(o, _)| (*o).to_string()).collect()
}

/// Runs paper 001's experiments on the world section's datasets (which must have been
/// collected into `ctx.out` first).
pub fn demo(ctx: &DemoContext) -> Result<StabilityResults, ExperimentError> {
    let params = ExperimentParams::for_budget(ctx.budget, ctx.seed);
    let model = &params.model;
    let d001 = records(ctx, FILE_001)?;
    let studies = PAPER_001
        .iter()
        .map(|(o, _)| study_object(&d001, o, model, ctx.progress))
        .collect::<Result<Vec<ObjectStudy>, _>>()?;
    let dedge = records(ctx, FILE_001_EDGE)?;
    let edge = study_object(&dedge, "box", model, ctx.progress)?;
    let pooled: Vec<GraspRecord> = d001.iter().chain(&dedge).cloned().collect();
    let pooled = pooled_study(&pooled, model, ctx.progress)?;
    let curves = studies
        .iter()
        .map(|study| learning_curves(&d001, study, model, &params.curve, ctx.progress))
        .collect::<Result<Vec<_>, _>>()?;
    let d002 = records(ctx, FILE_002)?;
    let cross_object = cross_object::study(
        &d002,
        ctx.catalog,
        &names(&PAPER_002_TRAINING),
        &names(&PAPER_002_NOVEL),
        Variant::TactilePose,
        model,
    )?;
    Ok(StabilityResults {
        params,
        studies,
        edge,
        pooled,
        curves,
        cross_object,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::Budget;
    use crate::progress::Silent;
    use tactus_sim::Catalog;

    #[test]
    fn without_the_world_files_the_section_names_the_missing_one() {
        // The whole section on synthetic datasets runs in tactus-report's tests, which also
        // check what it shows.
        let catalog = Catalog::default_catalog().unwrap();
        let empty = tempfile::tempdir().unwrap();
        let ctx = DemoContext {
            out: empty.path().to_path_buf(),
            seed: 1,
            catalog: &catalog,
            progress: &Silent,
            budget: Budget::Reduced,
            note: &|_| (),
        };
        let e = demo(&ctx).unwrap_err().to_string();
        assert!(e.contains(FILE_001), "{e}");
    }
}
