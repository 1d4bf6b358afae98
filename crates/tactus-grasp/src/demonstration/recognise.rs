//! Paper 004, section V: one left-to-right HMM a grasp, trained by Baum-Welch, and the online
//! recogniser that scores every new observation (Eq. 3 to Eq. 5).
use std::collections::VecDeque;

use serde::{Deserialize, Serialize};
use tactus_learn::hmm::{Alphabet, DiscreteHmm, Hmm, HmmParams, HmmWorkspace};

use super::features::{Observation, STREAMS, SYMBOLS};
use crate::error::GraspError;
/// Index of the largest value (the first of equals), shared with the reflex's decisions.
pub use crate::reflex::model::argmax;

/// Settings of the models and of the online recogniser.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecogniserParams {
    /// The HMMs: five left-to-right states (section V), Baum-Welch settings, emission floor.
    pub hmm: HmmParams,
    /// Eq. 3's `minSeqL` and `maxSeqL` (paper: 3 and 20).
    pub min_seq_len: usize,
    pub max_seq_len: usize,
    /// Eq. 3's penalty term `N_obs^(-N_d (maxSeqL - i))`; off compares raw likelihoods (which
    /// always favours the shortest length).
    pub penalty: bool,
    /// Eq. 5's `sigma`, in observations (paper: 1), and how many past observations its sum
    /// covers (paper: `i = -20 .. 0`). `(t_0 - t_i)` is counted in observations: the sum runs
    /// over the last observations, and with `sigma = 1` a kernel in seconds would weigh the
    /// 20 observations of a grasp of well under a second all alike.
    pub sigma: f64,
    pub smoothing_window: usize,
}

impl Default for RecogniserParams {
    fn default() -> Self {
        Self {
            hmm: HmmParams::default(),
            min_seq_len: 3,
            max_seq_len: 20,
            penalty: true,
            sigma: 1.0,
            smoothing_window: 20,
        }
    }
}

impl RecogniserParams {
    pub fn validate(&self) -> Result<(), GraspError> {
        let bad = |name: &str, value: String, reason: &str| {
            Err(GraspError::Config {
                name: format!("recogniser.{name}"),
                value,
                reason: reason.into(),
            })
        };
        if self.min_seq_len == 0 || self.min_seq_len > self.max_seq_len {
            return bad(
                "min_seq_len",
                format!("{} (max_seq_len {})", self.min_seq_len, self.max_seq_len),
                "needs 1 <= min_seq_len <= max_seq_len",
            );
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0) {
            return bad("sigma", self.sigma.to_string(), "must be positive");
        }
        Hmm::new(self.hmm)?;
        Ok(())
    }
}

/// One model per class (paper: the four grasps), trained on that class's sequences.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspModels {
    pub params: RecogniserParams,
    pub classes: Vec<String>,
    pub models: Vec<DiscreteHmm>,
    /// Baum-Welch iterations of each model.
    pub iterations: Vec<usize>,
}

impl GraspModels {
    /// Trains `lambda_j` for each class `j` by Baum-Welch on `sequences[j]` (flat, time-major
    /// observations of three 27-symbol streams; section V uses 20 a grasp).
    pub fn train(
        params: RecogniserParams,
        classes: Vec<String>,
        sequences: &[Vec<Vec<usize>>],
    ) -> Result<Self, GraspError> {
        params.validate()?;
        if classes.len() != sequences.len() || classes.len() < 2 {
            return Err(GraspError::Dataset(format!(
                "{} class names for {} classes of sequences (at least two needed)",
                classes.len(),
                sequences.len()
            )));
        }
        let hmm = Hmm::new(params.hmm)?;
        let alphabet = Alphabet::new(vec![SYMBOLS; STREAMS])?;
        let mut models = Vec::new();
        let mut iterations = Vec::new();
        for (name, seqs) in classes.iter().zip(sequences) {
            let seqs: Vec<&[usize]> = seqs
                .iter()
                .filter(|s| !s.is_empty())
                .map(Vec::as_slice)
                .collect();
            if seqs.is_empty() {
                return Err(GraspError::Dataset(format!(
                    "no training sequence of {name} has an observation"
                )));
            }
            let fit = hmm.fit(&alphabet, &seqs)?;
            iterations.push(fit.iterations);
            models.push(fit.model);
        }
        Ok(Self {
            params,
            classes,
            models,
            iterations,
        })
    }

    /// Checks models read from a file (serde checks each HMM alone): valid parameters, one
    /// model a class and at least two classes, every model over the three 27-symbol streams
    /// the recogniser feeds it, one iteration count a model. A tampered file would otherwise
    /// recognise with a class missing or index past the end of a model's emission rows.
    pub fn validate(&self) -> Result<(), GraspError> {
        self.params.validate()?;
        let (c, m, i) = (self.classes.len(), self.models.len(), self.iterations.len());
        if c != m || c < 2 || i != m {
            return Err(GraspError::Dataset(format!(
                "{c} classes, {m} models and {i} iteration counts: models needs one model a \
                 class (at least two) and iterations one count a model"
            )));
        }
        let streams = vec![SYMBOLS; STREAMS];
        for (name, model) in self.classes.iter().zip(&self.models) {
            if model.alphabet().symbols() != streams.as_slice() {
                return Err(GraspError::Dataset(format!(
                    "models: the model of {name} reads streams of {:?} symbols, the recogniser \
                     gives {streams:?}",
                    model.alphabet().symbols()
                )));
            }
        }
        Ok(())
    }

    /// A fresh online recogniser over these models.
    pub fn online(&self) -> Online<'_> {
        Online::new(self)
    }

    /// Runs the online recogniser over a whole sequence: one step an observation.
    pub fn recognise(&self, obs: &[Observation]) -> Result<Vec<Step>, GraspError> {
        let mut online = self.online();
        obs.iter().map(|o| online.push(o.symbols)).collect()
    }
}

/// What the recogniser says after one observation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// Eq. 3's `seqL`.
    pub seq_len: usize,
    /// Eq. 4: `log P_j`, the log-likelihood of the last `seqL` observations under each model.
    pub log_likelihood: Vec<f64>,
    /// Eq. 5: `log W(P_j)`, the Gaussian-smoothed likelihoods (in log, formed without
    /// leaving the log domain).
    pub log_smoothed: Vec<f64>,
    /// The most likely class: the largest `W(P_j)`.
    pub best: usize,
}

/// The online recogniser of section V: keeps the last `maxSeqL` observations and the last
/// Eq. 4 likelihoods, and for each new observation
/// 1. scores every suffix of the window under every model (one backward pass a model),
/// 2. picks `seqL` by Eq. 3,
/// 3. takes Eq. 4's likelihoods at that length,
/// 4. smooths them over the past observations by Eq. 5.
///
/// While fewer than `minSeqL` observations have come, all of them are scored (there is no
/// other choice); it allocates only while its buffers first grow.
#[derive(Debug, Clone)]
pub struct Online<'a> {
    models: &'a GraspModels,
    window: VecDeque<usize>,
    flat: Vec<usize>,
    suffix: Vec<Vec<f64>>,
    past: VecDeque<Vec<f64>>,
    ws: HmmWorkspace,
}

/// `log sum_k exp(v_k)`, exact for `-inf` entries.
fn log_sum_exp(v: impl Iterator<Item = f64> + Clone) -> f64 {
    let m = v.clone().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + v.map(|x| (x - m).exp()).sum::<f64>().ln()
}

impl<'a> Online<'a> {
    pub fn new(models: &'a GraspModels) -> Self {
        let k = models.models.len();
        Self {
            models,
            window: VecDeque::new(),
            flat: Vec::new(),
            suffix: vec![Vec::new(); k],
            past: VecDeque::new(),
            ws: HmmWorkspace::new(),
        }
    }

    /// Forgets every observation.
    pub fn reset(&mut self) {
        self.window.clear();
        self.past.clear();
    }

    /// Eq. 3's score of length `i` given the best model's log-likelihood: with
    /// `ln(N_obs^(-N_d (maxSeqL - i))) = -N_d (maxSeqL - i) ln N_obs`.
    fn penalised(&self, i: usize, log_p: f64) -> f64 {
        let p = &self.models.params;
        if !p.penalty {
            return log_p;
        }
        let missing = p.max_seq_len.saturating_sub(i) as f64;
        log_p - (STREAMS as f64) * missing * (SYMBOLS as f64).ln()
    }

    /// Takes one observation (thumb, index, little finger symbols) and returns the step.
    pub fn push(&mut self, symbols: [usize; 3]) -> Result<Step, GraspError> {
        let p = self.models.params;
        self.window.extend(symbols);
        while self.window.len() > p.max_seq_len * STREAMS {
            self.window.drain(..STREAMS);
        }
        self.flat.clear();
        self.flat.extend(self.window.iter().copied());
        let t_len = self.flat.len() / STREAMS;
        for (m, out) in self.models.models.iter().zip(&mut self.suffix) {
            out.resize(t_len, 0.0);
            m.suffix_log_likelihoods(&self.flat, out, &mut self.ws)?;
        }
        // suffix[j][k] scores the last t_len - k observations; length i starts at t_len - i.
        let lo = p.min_seq_len.min(t_len);
        let mut best_len = (f64::NEG_INFINITY, t_len);
        for i in lo..=t_len {
            let best_model = self
                .suffix
                .iter()
                .map(|s| s[t_len - i])
                .fold(f64::NEG_INFINITY, f64::max);
            let score = self.penalised(i, best_model);
            if score > best_len.0 {
                best_len = (score, i);
            }
        }
        let seq_len = best_len.1;
        let log_likelihood: Vec<f64> = self.suffix.iter().map(|s| s[t_len - seq_len]).collect();
        self.past.push_front(log_likelihood.clone());
        self.past.truncate(p.smoothing_window + 1);
        let norm = (p.sigma * (2.0 * std::f64::consts::PI).sqrt()).ln();
        let log_smoothed: Vec<f64> = (0..log_likelihood.len())
            .map(|j| {
                log_sum_exp(self.past.iter().enumerate().map(|(age, lp)| {
                    let a = age as f64;
                    lp[j] - a * a / (2.0 * p.sigma * p.sigma)
                })) - norm
            })
            .collect();
        let best = argmax(&log_smoothed);
        Ok(Step {
            seq_len,
            log_likelihood,
            log_smoothed,
            best,
        })
    }
}

/// The class the recogniser named at time `t`: the step of the last observation at or before
/// `t`, `None` when no observation had come yet.
pub fn decision_at(obs: &[Observation], steps: &[Step], t: f64) -> Option<usize> {
    obs.iter()
        .zip(steps)
        .take_while(|(o, _)| o.time <= t + 1e-9)
        .last()
        .map(|(_, s)| s.best)
}
