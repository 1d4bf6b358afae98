//! The MiniSom parity fixture (tests/fixtures/som_minisom.json, written by
//! bench/peers/minisom_fixture.py) and the map it describes, shared by the parity test and the
//! benchmark so that both train the map MiniSom trained. Included by `#[path]` from each.
#![allow(dead_code)] // the benchmark reads only the settings, not MiniSom's results
use serde::Deserialize;
use tactus_learn::rows::RowMatrix;
use tactus_learn::som::{Order, Schedule, Som, SomInit, SomParams};

#[derive(Deserialize)]
pub struct Fixture {
    pub minisom_version: String,
    pub rows: usize,
    pub cols: usize,
    pub sigma: f64,
    pub learning_rate: f64,
    pub data: Vec<Vec<f64>>,
    pub initial_weights: Vec<Vec<f64>>,
    pub iterations: Run,
    pub epochs: Run,
}

/// One training of MiniSom's and what it ended with.
#[derive(Deserialize)]
pub struct Run {
    pub num_iteration: u64,
    pub use_epochs: bool,
    pub final_weights: Vec<Vec<f64>>,
    pub winners: Vec<usize>,
    pub quantization_error: f64,
    pub topographic_error: f64,
}

impl Run {
    /// MiniSom's `num_iteration` counts steps, or passes over the data with `use_epochs`.
    pub fn schedule(&self) -> Schedule {
        if self.use_epochs {
            Schedule::Epochs(self.num_iteration)
        } else {
            Schedule::Iterations(self.num_iteration)
        }
    }
}

pub fn fixture() -> Fixture {
    serde_json::from_str(include_str!("../fixtures/som_minisom.json")).unwrap()
}

impl Fixture {
    pub fn data(&self) -> RowMatrix {
        RowMatrix::from_rows(&self.data).unwrap()
    }

    /// The fixture's map, trained in sequential order from its initial weights for `run`.
    pub fn som(&self, run: &Run) -> Som {
        Som::new(SomParams {
            rows: self.rows,
            cols: self.cols,
            sigma: self.sigma,
            learning_rate: self.learning_rate,
            schedule: run.schedule(),
            order: Order::Sequential,
            init: SomInit::Weights(self.initial_weights.clone()),
            seed: 0,
        })
        .unwrap()
    }
}
