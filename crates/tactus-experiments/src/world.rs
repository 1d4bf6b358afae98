//! The simulated world of papers 001 and 002: the datasets every grasp experiment learns from,
//! and what they hold (the stable/unstable mix per object and configuration).
use serde::Serialize;
use tactus_io::summary::{Summary, summarize};
use tactus_sim::collect::{CollectionParams, Protocol};

use crate::collection::CollectionReport;
use crate::demo::DemoContext;
use crate::error::ExperimentError;
use crate::pictures::{Pictures, grasp_pictures};

/// Paper 001 IV-A: the detergent bottle (232 grasps) and the coffee pot (110).
pub const PAPER_001: [(&str, usize); 2] = [("detergent_bottle", 232), ("coffee_pot", 110)];
/// Paper 002 V: the training objects (584 grasps in all) ...
pub const PAPER_002_TRAINING: [(&str, usize); 4] = [
    ("box_002", 134),
    ("oval_bottle", 170),
    ("cylindrical_bottle", 138),
    ("spray_bottle", 142),
];
/// ... and the novel objects (their test grasps: 14 and 10 unstable ones; the counts here are
/// the explored grasps they are drawn from, enough for the failed ones on any seed tried: the
/// money box holds in about 70% of its grasps).
pub const PAPER_002_NOVEL: [(&str, usize); 4] = [
    ("pringles_can", 50),
    ("milk_bottle", 40),
    ("money_box", 50),
    ("mug", 40),
];

/// The dataset file names in the output directory.
pub const FILE_001: &str = "grasps_001.parquet";
pub const FILE_001_EDGE: &str = "grasps_001_box_edge.parquet";
pub const FILE_002: &str = "grasps_002.parquet";

/// Trial counts: the papers' own, under either budget. Collecting is cheap (the whole demo,
/// with the 1106 trials of papers 001 and 002, takes 44 s on 2 idle cores), and a quarter of
/// the data made Table I too noisy to compare with the paper, so the reduced budget shrinks the
/// searches, not the data.
pub fn counts(list: &[(&str, usize)]) -> Vec<(String, usize)> {
    list.iter().map(|(o, n)| ((*o).to_string(), *n)).collect()
}

/// One of the world's datasets: what it is, what it holds and how it was made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetMix {
    /// What the dataset is for (the paper's section).
    pub title: String,
    /// Its file name in the output directory.
    pub file: String,
    /// The collection that made it: its parameters and the trials per object, in order.
    pub params: CollectionParams,
    pub counts: Vec<(String, usize)>,
    /// Trials and verdicts per object and configuration.
    pub summary: Summary,
    /// What this run collected, resumed or reused.
    pub collection: CollectionReport,
}

/// The world section's results: its datasets, in the order they were collected, and pictures
/// of a stable and a failed grasp of each of paper 001's objects, then of paper 002's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorldResults {
    pub datasets: Vec<DatasetMix>,
    pub pictures: Pictures,
}

/// Collects (or reuses) the demo's datasets and says what they hold.
pub fn demo(ctx: &DemoContext) -> Result<WorldResults, ExperimentError> {
    let sdh = "sdh";
    let mix = |title: &str, file: &str, params: CollectionParams, counts: Vec<(String, usize)>| {
        let (data, collection) = ctx.dataset(file, &params, &counts)?;
        let mix = DatasetMix {
            title: title.into(),
            file: file.into(),
            params,
            counts,
            summary: summarize(&data),
            collection,
        };
        Ok::<_, ExperimentError>((mix, data))
    };
    let box_obj = ctx.catalog.get("box")?;
    let edge = Protocol::Edge {
        direction: [0.0, 1.0, 0.0],
        extent: box_obj.size().y / 2.0 - 0.01,
    };
    let mut list002: Vec<(String, usize)> = counts(&PAPER_002_TRAINING);
    list002.extend(counts(&PAPER_002_NOVEL));
    let (d001_mix, d001) = mix(
        "Paper 001 IV-A: exploration around the seed grasps",
        FILE_001,
        ctx.params(sdh, Protocol::Explore),
        counts(&PAPER_001),
    )?;
    let (d002_mix, d002) = mix(
        "Paper 002 V: training and novel objects",
        FILE_002,
        ctx.params(sdh, Protocol::Explore),
        list002,
    )?;
    let datasets = vec![
        d001_mix,
        mix(
            "Paper 001 IV-B: the box's top edge, middle to extremity",
            FILE_001_EDGE,
            ctx.params(sdh, edge),
            vec![("box".into(), 50)],
        )?
        .0,
        d002_mix,
    ];
    let names = |list: &[(&'static str, usize)]| list.iter().map(|(o, _)| *o).collect::<Vec<_>>();
    let mut objects002 = names(&PAPER_002_TRAINING);
    objects002.extend(names(&PAPER_002_NOVEL));
    let p001 = grasp_pictures(
        ctx.catalog,
        &datasets[0].params,
        &d001.records,
        &names(&PAPER_001),
        &ctx.out,
    )?;
    let pictures = match p001 {
        Pictures::Drawn(mut drawn) => match grasp_pictures(
            ctx.catalog,
            &datasets[2].params,
            &d002.records,
            &objects002,
            &ctx.out,
        )? {
            Pictures::Drawn(more) => {
                drawn.extend(more);
                Pictures::Drawn(drawn)
            }
            missing => missing,
        },
        missing => missing,
    };
    Ok(WorldResults { datasets, pictures })
}
