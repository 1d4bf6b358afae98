//! The reflex model's inputs: paper 000's joint distances `d_j = |q*_j - q_j|` (section IV-B,
//! Eq. 4) and their pairwise products, and beyond the paper the fingertip pressures.
use serde::{Deserialize, Serialize};

use crate::error::GraspError;

/// One input of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Factor {
    /// `d_j = |q*_j - q_j|` of joint `j` (rad). Paper 000, section IV-B.
    Distance { joint: usize },
    /// The summed pressure counts of tactile array `array`, in thousands of counts (beyond
    /// the paper: the sensors the paper's model ignores).
    Pressure { array: usize },
    /// `q_j - q*_j` of joint `j` (rad), the signed offset whose magnitude is `d_j` (beyond the
    /// paper: which way a joint is off tells forward from backward).
    Signed { joint: usize },
}

/// A term of the model: the constant (no factors), one factor, or the product of two (the
/// paper's interactions, e.g. `d_index * d_pinky` in Eq. 4).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Term {
    pub factors: Vec<Factor>,
}

impl Term {
    /// The constant term.
    pub fn constant() -> Self {
        Self {
            factors: Vec::new(),
        }
    }

    /// The term's value for one sample's factor values.
    #[inline]
    pub fn value(&self, d: &[f64], p: &[f64], signed: &[f64]) -> f64 {
        let mut v = 1.0;
        for f in &self.factors {
            v *= match *f {
                Factor::Distance { joint } => d[joint],
                Factor::Pressure { array } => p[array],
                Factor::Signed { joint } => signed[joint],
            };
        }
        v
    }

    /// A readable name, from the joints' and arrays' names (`d_index*d_pinky`).
    pub fn name(&self, joints: &[String], arrays: &[String]) -> String {
        if self.factors.is_empty() {
            return "const".into();
        }
        self.factors
            .iter()
            .map(|f| match *f {
                Factor::Distance { joint } => format!(
                    "d_{}",
                    joints.get(joint).map_or(joint.to_string(), Clone::clone)
                ),
                Factor::Pressure { array } => format!(
                    "p_{}",
                    arrays.get(array).map_or(array.to_string(), Clone::clone)
                ),
                Factor::Signed { joint } => format!(
                    "s_{}",
                    joints.get(joint).map_or(joint.to_string(), Clone::clone)
                ),
            })
            .collect::<Vec<_>>()
            .join("*")
    }
}

/// The candidate terms of the selection: the constant, every `d_j`, every product `d_i d_j`
/// (i < j), with `pressure` every array's pressure, and with `signed` every joint's signed
/// offset. Paper 000, section III-C: "a logistic regression analysis on all collected
/// variables as well as interactions between variables".
pub fn candidate_terms(
    n_joints: usize,
    n_arrays: usize,
    pressure: bool,
    signed: bool,
) -> Vec<Term> {
    let mut t = vec![Term::constant()];
    for j in 0..n_joints {
        t.push(Term {
            factors: vec![Factor::Distance { joint: j }],
        });
    }
    for i in 0..n_joints {
        for j in i + 1..n_joints {
            t.push(Term {
                factors: vec![Factor::Distance { joint: i }, Factor::Distance { joint: j }],
            });
        }
    }
    if signed {
        for j in 0..n_joints {
            t.push(Term {
                factors: vec![Factor::Signed { joint: j }],
            });
        }
    }
    if pressure {
        for a in 0..n_arrays {
            t.push(Term {
                factors: vec![Factor::Pressure { array: a }],
            });
        }
    }
    t
}

/// Writes `d_j = |q*_j - q_j|` into `out` and `q_j - q*_j` into `signed`. Paper 000, section
/// IV-B.
#[inline]
pub fn distances(
    reference: &[f64],
    q: &[f64],
    out: &mut [f64],
    signed: &mut [f64],
) -> Result<(), GraspError> {
    if reference.len() != q.len() || out.len() != q.len() || signed.len() != q.len() {
        return Err(GraspError::FeatureLayout {
            what: "reflex joint distances".into(),
            expected: format!("{} joints", reference.len()),
            got: format!("{} joints", q.len()),
        });
    }
    for (((o, s), r), v) in out.iter_mut().zip(signed.iter_mut()).zip(reference).zip(q) {
        *s = v - r;
        *o = s.abs();
    }
    Ok(())
}

/// The pressure factor of a tactile array: its cells' summed counts over 1000.
pub fn pressure(cells: &[f64]) -> f64 {
    cells.iter().sum::<f64>() / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_are_the_constant_the_distances_and_their_products() {
        let t = candidate_terms(6, 5, false, false);
        assert_eq!(t.len(), 1 + 6 + 15);
        assert_eq!(candidate_terms(6, 5, true, false).len(), 1 + 6 + 15 + 5);
        assert_eq!(candidate_terms(6, 5, true, true).len(), 1 + 6 + 15 + 6 + 5);
        let names: Vec<String> = ["index", "middle", "ring", "pinky", "tf", "tr"]
            .map(String::from)
            .to_vec();
        let ip = t
            .iter()
            .find(|x| x.name(&names, &[]) == "d_index*d_pinky")
            .unwrap();
        let mut d = vec![0.0; 6];
        let mut s = vec![0.0; 6];
        let q = [1.5, 2.0, 2.0, 4.25, 0.0, 0.0];
        distances(&[1.0, 2.0, 3.0, 4.0, 0.0, 0.0], &q, &mut d, &mut s).unwrap();
        assert_eq!(d, vec![0.5, 0.0, 1.0, 0.25, 0.0, 0.0]);
        assert_eq!(s, vec![0.5, 0.0, -1.0, 0.25, 0.0, 0.0]);
        assert!((ip.value(&d, &[], &s) - 0.125).abs() < 1e-15);
        assert_eq!(t[0].value(&d, &[], &s), 1.0);
        assert!(distances(&[1.0], &[1.0, 2.0], &mut d, &mut s).is_err());
    }
}
