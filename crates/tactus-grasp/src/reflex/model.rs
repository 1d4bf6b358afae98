//! The grasp reflex model of paper 000: a multinomial logistic regression over the joint
//! distances to a reference secure grasp (section III-C, Eq. 1, 4), its terms chosen by
//! likelihood-ratio tests at p < 0.01 (section IV-B), the decision of Eq. 2 and the secure rule
//! `P(secure_grasp) > p*`, and the policy of Eq. 3.
use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};
use tactus_learn::logistic::{
    LogisticParams, LogisticRegression, SelectionCriterion, SelectionDirection, SelectionParams,
    select_columns,
};
use tactus_learn::rows::RowMatrix;

use super::features::{Term, candidate_terms, distances, pressure};
use super::state::{Action, State};
use crate::error::GraspError;

/// Kind and layout of the model file (tactus-io's versioned JSON).
pub const MODEL_KIND: &str = "grasp-reflex";
pub const MODEL_SCHEMA: u32 = 1;

/// The reflex's constants. Defaults are the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReflexParams {
    /// Secure when `P(secure_grasp) > p_star`. Paper 000, section IV-C: 0.10.
    pub p_star: f64,
    /// Translation step of Eq. 3 (m). Paper 000, section IV-A.1: 0.03.
    pub delta: f64,
    /// Rotation step of the rotational states (rad); not in the paper.
    pub rotation_step: f64,
    /// Adjustments before the reflex gives up (the paper continues "indefinitely").
    pub step_budget: usize,
    /// Significance for a term to enter the model. Paper 000, section IV-B: 0.01.
    pub alpha: f64,
    /// Offer the fingertip pressures as candidate terms (beyond the paper).
    pub pressure_terms: bool,
    /// Offer the signed joint offsets `q_j - q*_j` as candidate terms (beyond the paper).
    pub signed_terms: bool,
    /// Ridge penalty of the fit. The paper's regression is unpenalised, but its maximum
    /// likelihood does not exist when a state is separable from the others (no_contact is:
    /// fingers closed on air are far from every reference), and Newton's method then diverges
    /// and the selection stalls; 1e-4 keeps the fit finite while leaving the other states'
    /// coefficients near their unpenalised values. Wald inference is then that of the
    /// penalised information. 0 gives the unpenalised fit.
    pub l2_penalty: f64,
}

impl Default for ReflexParams {
    fn default() -> Self {
        Self {
            p_star: 0.10,
            delta: 0.03,
            rotation_step: 10f64.to_radians(),
            step_budget: 10,
            alpha: 0.01,
            pressure_terms: false,
            signed_terms: false,
            l2_penalty: 1e-4,
        }
    }
}

impl ReflexParams {
    /// Checks every value, naming the one at fault.
    pub fn validate(&self) -> Result<(), GraspError> {
        let bad = |name: &str, value: String, reason: &str| {
            Err(GraspError::Config {
                name: name.into(),
                value,
                reason: reason.into(),
            })
        };
        if !(self.p_star > 0.0 && self.p_star < 1.0) {
            return bad("p_star", self.p_star.to_string(), "must be in (0, 1)");
        }
        if !(self.delta.is_finite() && self.delta > 0.0 && self.delta < 0.5) {
            return bad("delta", self.delta.to_string(), "must be in (0, 0.5) m");
        }
        if !(self.rotation_step.is_finite() && self.rotation_step > 0.0 && self.rotation_step < 1.6)
        {
            return bad(
                "rotation_step",
                self.rotation_step.to_string(),
                "must be in (0, pi/2) rad",
            );
        }
        if self.step_budget == 0 {
            return bad("step_budget", "0".into(), "must be at least 1");
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return bad("alpha", self.alpha.to_string(), "must be in (0, 1)");
        }
        if !(self.l2_penalty.is_finite() && self.l2_penalty >= 0.0) {
            return bad("l2_penalty", self.l2_penalty.to_string(), "must be >= 0");
        }
        Ok(())
    }
}

/// One labelled reading of the training data (section IV-B): the joints as the hand reported
/// them, each tactile array's pressure factor, the state the teacher labelled, and the
/// reference secure configuration of the tool it was taken on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelledReading {
    pub tool: String,
    pub state: State,
    /// Which placement of the hand (0..) the reading was taken at; readings of one placement
    /// share its noise-free pose, so validation holds out whole placements.
    pub placement: usize,
    pub joints: Vec<f64>,
    pub pressure: Vec<f64>,
    pub reference: Vec<f64>,
}

/// A term that survived selection, with its Wald inference per class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TermFit {
    pub term: Term,
    pub name: String,
    /// Coefficient per non-reference class (classes in [`ReflexModel::states`] order, the
    /// first being the reference).
    pub coef: Vec<f64>,
    pub std_err: Vec<f64>,
    pub z: Vec<f64>,
    pub p: Vec<f64>,
}

/// The fitted model and everything `explain` prints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReflexModel {
    pub params: ReflexParams,
    /// The classes; the first is the regression's reference class.
    pub states: Vec<State>,
    pub joint_names: Vec<String>,
    pub array_names: Vec<String>,
    pub terms: Vec<TermFit>,
    /// The candidate terms the selection started from (names).
    pub candidates: Vec<String>,
    /// Log-likelihood of the model, of the constant-only model, LR statistic, its degrees of
    /// freedom and p-value (the LR test of the model against the null).
    pub llf: f64,
    pub llnull: f64,
    pub llr: f64,
    pub df_model: usize,
    pub llr_pvalue: f64,
    pub aic: f64,
    pub n_train: usize,
    pub n_validation: usize,
    /// Share of validation readings whose Eq. 2 state is their label.
    pub validation_accuracy: f64,
    /// Confusion counts, `[label][predicted]`, on the validation readings.
    pub confusion: Vec<Vec<usize>>,
    /// Tools whose readings trained the model and their reference configurations.
    pub training_tools: Vec<(String, Vec<f64>)>,
}

/// What the reflex decides for one reading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// `P(s)` for each of the model's states (Eq. 1).
    pub probabilities: Vec<f64>,
    /// The most probable state (Eq. 2).
    pub state: State,
    /// `P(secure_grasp) > p*`.
    pub secure: bool,
    /// The adjustment of Eq. 3 (none when secure).
    pub action: Action,
}

/// Buffers for [`ReflexModel::decide_into`], so a decision allocates nothing.
#[derive(Debug, Clone)]
pub struct Scratch {
    d: Vec<f64>,
    signed: Vec<f64>,
    eta: Vec<f64>,
}

impl ReflexModel {
    /// Trains the model (section IV-B): features of every reading against its tool's
    /// reference, placements split into training (the first `train_share` of each state's
    /// placements, by index) and validation, forward selection of the candidate terms by LR test
    /// at `params.alpha` from the constant, and the validation accuracy of the selected model.
    pub fn train(
        readings: &[LabelledReading],
        states: &[State],
        joint_names: Vec<String>,
        array_names: Vec<String>,
        params: ReflexParams,
        train_share: f64,
    ) -> Result<Self, GraspError> {
        params.validate()?;
        if readings.is_empty() {
            return Err(GraspError::Dataset("no labelled readings".into()));
        }
        if !(train_share > 0.0 && train_share < 1.0) {
            return Err(GraspError::Config {
                name: "train_share".into(),
                value: train_share.to_string(),
                reason: "must be in (0, 1)".into(),
            });
        }
        let nj = joint_names.len();
        let na = array_names.len();
        for (i, r) in readings.iter().enumerate() {
            if r.joints.len() != nj || r.reference.len() != nj || r.pressure.len() != na {
                return Err(GraspError::FeatureLayout {
                    what: format!("labelled reading {i}"),
                    expected: format!("{nj} joints and {na} arrays"),
                    got: format!("{} joints and {} arrays", r.joints.len(), r.pressure.len()),
                });
            }
            if !states.contains(&r.state) {
                return Err(GraspError::Dataset(format!(
                    "reading {i} is labelled {}, not one of the model's states",
                    r.state
                )));
            }
        }
        let candidates = candidate_terms(nj, na, params.pressure_terms, params.signed_terms);
        let cand_names: Vec<String> = candidates
            .iter()
            .map(|t| t.name(&joint_names, &array_names))
            .collect();
        // Split by placement: per (tool, state), placements sorted; the first share train.
        let mut is_train = vec![false; readings.len()];
        for tool in readings
            .iter()
            .map(|r| &r.tool)
            .collect::<std::collections::BTreeSet<_>>()
        {
            for &s in states {
                let mut pl: Vec<usize> = readings
                    .iter()
                    .filter(|r| &r.tool == tool && r.state == s)
                    .map(|r| r.placement)
                    .collect();
                pl.sort_unstable();
                pl.dedup();
                let n_train = ((pl.len() as f64 * train_share).round() as usize)
                    .clamp(1.min(pl.len()), pl.len().saturating_sub(1).max(1));
                for (i, r) in readings.iter().enumerate() {
                    if &r.tool == tool && r.state == s && pl[..n_train].contains(&r.placement) {
                        is_train[i] = true;
                    }
                }
            }
        }
        let rows = |train: bool| -> Result<(RowMatrix, Vec<usize>), GraspError> {
            let mut data = Vec::new();
            let mut y = Vec::new();
            let mut d = vec![0.0; nj];
            let mut sg = vec![0.0; nj];
            for (r, _) in readings.iter().zip(&is_train).filter(|(_, t)| **t == train) {
                distances(&r.reference, &r.joints, &mut d, &mut sg)?;
                data.extend(candidates.iter().map(|t| t.value(&d, &r.pressure, &sg)));
                y.push(states.iter().position(|s| *s == r.state).unwrap_or(0));
            }
            let n = y.len();
            Ok((RowMatrix::new(n, candidates.len(), data)?, y))
        };
        let (xt, yt) = rows(true)?;
        let (xv, yv) = rows(false)?;
        let model = LogisticRegression::new(LogisticParams {
            l2_penalty: params.l2_penalty,
            ..LogisticParams::default()
        })?;
        let sel = select_columns(
            &model,
            &xt,
            &yt,
            states.len(),
            &SelectionParams {
                criterion: SelectionCriterion::LikelihoodRatio {
                    alpha: params.alpha,
                },
                direction: SelectionDirection::Forward,
                forced: vec![0],
            },
        )?;
        let fit = &sel.fit;
        let k = states.len() - 1;
        let terms: Vec<TermFit> = sel
            .columns
            .iter()
            .enumerate()
            .map(|(row, &c)| TermFit {
                term: candidates[c].clone(),
                name: cand_names[c].clone(),
                coef: (0..k).map(|j| fit.params[(row, j)]).collect(),
                std_err: (0..k).map(|j| fit.bse[(row, j)]).collect(),
                z: (0..k).map(|j| fit.z[(row, j)]).collect(),
                p: (0..k).map(|j| fit.pvalues[(row, j)]).collect(),
            })
            .collect();
        let mut m = ReflexModel {
            params,
            states: states.to_vec(),
            joint_names,
            array_names,
            terms,
            candidates: cand_names,
            llf: fit.llf,
            llnull: fit.llnull,
            llr: fit.llr,
            df_model: fit.df_model,
            llr_pvalue: fit.llr_pvalue,
            aic: fit.aic,
            n_train: yt.len(),
            n_validation: yv.len(),
            validation_accuracy: 0.0,
            confusion: vec![vec![0; states.len()]; states.len()],
            training_tools: Vec::new(),
        };
        let mut tools: Vec<(String, Vec<f64>)> = Vec::new();
        for r in readings {
            if !tools.iter().any(|(t, _)| *t == r.tool) {
                tools.push((r.tool.clone(), r.reference.clone()));
            }
        }
        m.training_tools = tools;
        let mut scratch = m.scratch();
        let mut probs = vec![0.0; states.len()];
        let mut right = 0;
        for (r, _) in readings.iter().zip(&is_train).filter(|(_, t)| !**t) {
            m.probabilities_into(
                &r.joints,
                &r.pressure,
                &r.reference,
                &mut scratch,
                &mut probs,
            )?;
            let pred = argmax(&probs);
            let label = states.iter().position(|s| *s == r.state).unwrap_or(0);
            m.confusion[label][pred] += 1;
            right += usize::from(pred == label);
        }
        let _ = xv;
        m.validation_accuracy = if yv.is_empty() {
            f64::NAN
        } else {
            right as f64 / yv.len() as f64
        };
        Ok(m)
    }

    /// Buffers sized for this model.
    pub fn scratch(&self) -> Scratch {
        Scratch {
            d: vec![0.0; self.joint_names.len()],
            signed: vec![0.0; self.joint_names.len()],
            eta: vec![0.0; self.states.len()],
        }
    }

    /// `P(s)` for each state (Paper 000, Eq. 1 with Eq. 4's form: the multinomial logit of the
    /// selected terms), into `out`, allocating nothing.
    pub fn probabilities_into(
        &self,
        joints: &[f64],
        pressures: &[f64],
        reference: &[f64],
        scratch: &mut Scratch,
        out: &mut [f64],
    ) -> Result<(), GraspError> {
        if pressures.len() != self.array_names.len() || out.len() != self.states.len() {
            return Err(GraspError::FeatureLayout {
                what: "reflex reading".into(),
                expected: format!("{} arrays", self.array_names.len()),
                got: format!("{} arrays", pressures.len()),
            });
        }
        distances(reference, joints, &mut scratch.d, &mut scratch.signed)?;
        scratch.eta.iter_mut().for_each(|e| *e = 0.0);
        for t in &self.terms {
            let v = t.term.value(&scratch.d, pressures, &scratch.signed);
            for (e, c) in scratch.eta[1..].iter_mut().zip(&t.coef) {
                *e += c * v;
            }
        }
        let mx = scratch
            .eta
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let mut s = 0.0;
        for (o, e) in out.iter_mut().zip(&scratch.eta) {
            *o = (e - mx).exp();
            s += *o;
        }
        out.iter_mut().for_each(|o| *o /= s);
        if out.iter().any(|v| !v.is_finite()) {
            return Err(GraspError::Core(tactus_core::CoreError::NonFinite {
                what: "reflex probabilities".into(),
                index: 0,
                value: f64::NAN,
            }));
        }
        Ok(())
    }

    /// One reflex decision: features, model, Eq. 2, the p* rule and Eq. 3.
    pub fn decide_into(
        &self,
        joints: &[f64],
        pressures: &[f64],
        reference: &[f64],
        scratch: &mut Scratch,
        probabilities: &mut [f64],
    ) -> Result<(State, bool, Action), GraspError> {
        self.probabilities_into(joints, pressures, reference, scratch, probabilities)?;
        let state = self.states[argmax(probabilities)];
        let secure = self
            .states
            .iter()
            .position(|s| *s == State::SecureGrasp)
            .is_some_and(|k| probabilities[k] > self.params.p_star);
        let action = if secure {
            Action::Stay
        } else {
            state.action(self.params.delta, self.params.rotation_step)
        };
        Ok((state, secure, action))
    }

    /// [`Self::decide_into`] returning a [`Decision`].
    pub fn decide(
        &self,
        joints: &[f64],
        pressures: &[f64],
        reference: &[f64],
    ) -> Result<Decision, GraspError> {
        let mut scratch = self.scratch();
        let mut p = vec![0.0; self.states.len()];
        let (state, secure, action) =
            self.decide_into(joints, pressures, reference, &mut scratch, &mut p)?;
        Ok(Decision {
            probabilities: p,
            state,
            secure,
            action,
        })
    }

    /// Writes the model as versioned JSON.
    pub fn save(&self, path: &Path) -> Result<(), GraspError> {
        Ok(tactus_io::model::save_json(
            path,
            MODEL_KIND,
            MODEL_SCHEMA,
            self,
        )?)
    }

    /// Reads a model written by [`Self::save`].
    pub fn load(path: &Path) -> Result<Self, GraspError> {
        let m: Self = tactus_io::model::load_json(path, MODEL_KIND, MODEL_SCHEMA)?;
        m.params.validate()?;
        let k = m.states.len().saturating_sub(1);
        if m.states.len() < 2 || m.terms.iter().any(|t| t.coef.len() != k) {
            return Err(GraspError::Dataset(format!(
                "{}: the model's coefficients do not match its {} states",
                path.display(),
                m.states.len()
            )));
        }
        Ok(m)
    }

    /// The model as statsmodels prints a summary: terms, coefficients, standard errors, z and
    /// p per class, the LR test, the accuracy, and the decision rule in words.
    pub fn explain(&self) -> String {
        let mut s = String::new();
        let reference = self.states[0];
        let _ = writeln!(
            s,
            "Grasp reflex model (paper 000): multinomial logit, {} states, reference class {}",
            self.states.len(),
            reference
        );
        let _ = writeln!(
            s,
            "Trained on {} readings ({} held out for validation) of: {}",
            self.n_train,
            self.n_validation,
            self.training_tools
                .iter()
                .map(|(t, _)| t.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let _ = writeln!(
            s,
            "Log-likelihood {:.3}, null {:.3}; LR test {:.2} on {} df, p = {:.3e}; AIC {:.2}",
            self.llf, self.llnull, self.llr, self.df_model, self.llr_pvalue, self.aic
        );
        let _ = writeln!(
            s,
            "Validation accuracy {:.1}% (paper 000: about 89%)",
            100.0 * self.validation_accuracy
        );
        let _ = writeln!(
            s,
            "Terms kept at p < {} of {} candidates: {}",
            self.params.alpha,
            self.candidates.len(),
            self.terms
                .iter()
                .map(|t| t.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let w = self
            .terms
            .iter()
            .map(|t| t.name.len())
            .max()
            .unwrap_or(5)
            .max(10);
        for (k, st) in self.states.iter().enumerate().skip(1) {
            let _ = writeln!(s, "\n{st} vs {reference}");
            let _ = writeln!(
                s,
                "  {:<w$} {:>12} {:>10} {:>8} {:>10}",
                "", "coef", "std err", "z", "P>|z|"
            );
            for t in &self.terms {
                let _ = writeln!(
                    s,
                    "  {:<w$} {:>12.4} {:>10.4} {:>8.3} {:>10.3e}",
                    t.name,
                    t.coef[k - 1],
                    t.std_err[k - 1],
                    t.z[k - 1],
                    t.p[k - 1]
                );
            }
        }
        let _ = writeln!(s, "\nDecision rule:");
        let _ = writeln!(
            s,
            "  d_j = |q*_j - q_j| for each joint j, q* the tool's one secure reference grasp;"
        );
        let _ = writeln!(
            s,
            "  u_s = sum of the terms above times their coefficients for state s (0 for {reference});"
        );
        let _ = writeln!(s, "  P(s) = exp(u_s) / sum over states of exp(u).");
        let _ = writeln!(
            s,
            "  If P(secure_grasp) > {}: the grasp is secure, lift the tool.",
            self.params.p_star
        );
        let _ = writeln!(s, "  Otherwise take the most probable state and move:");
        for st in &self.states {
            let a = st.action(self.params.delta, self.params.rotation_step);
            let what = match a {
                Action::Stay => "no move".to_string(),
                Action::Translate(t) => {
                    let (k, v) = t
                        .iter()
                        .enumerate()
                        .find(|(_, v)| **v != 0.0)
                        .map_or((0, 0.0), |(k, v)| (k, *v));
                    format!("move {:+.0} mm along {}", v * 1000.0, ["x", "y", "z"][k])
                }
                Action::Rotate(r) => {
                    let (k, v) = r
                        .iter()
                        .enumerate()
                        .find(|(_, v)| **v != 0.0)
                        .map_or((0, 0.0), |(k, v)| (k, *v));
                    format!(
                        "turn {:+.0} degrees about {}",
                        v.to_degrees(),
                        ["x", "y", "z"][k]
                    )
                }
            };
            let _ = writeln!(s, "    {:<16} ({}): {what}", st.name(), st.words());
        }
        let _ = writeln!(
            s,
            "  Give up after {} adjustments without a secure grasp.",
            self.params.step_budget
        );
        s
    }
}

/// Index of the largest value (the first of equals).
pub fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if *x > v[best] {
            best = i;
        }
    }
    best
}

/// The pressure factors of a reading's tactile arrays, into `out`.
pub fn pressures_into(arrays: &[&[f64]], out: &mut [f64]) {
    for (o, a) in out.iter_mut().zip(arrays) {
        *o = pressure(a);
    }
}
