//! Which trials a dataset already holds, in about one bit a trial.
//!
//! A collection asks, for every trial it could run, whether the dataset (or its part files)
//! has it. A set of `(object, TrialId)` keys costs some 80 bytes a trial (an owned object name,
//! the id and the tree's nodes), and the collection adds every trial it writes, so its memory
//! followed its trials. Trial indices of one object and seed run from 0
//! to the trial count (every K-th of them for a shard), so a bit a possible index holds them in
//! a few hundred bytes for thousands of trials; indices far beyond any count (a hand-made file)
//! go to an ordinary set instead of a bitmap that long.
use std::collections::{BTreeMap, BTreeSet};

use tactus_core::TrialId;

/// Indices below this are bits of a bitmap (8 MiB for an object with this many trials); above,
/// entries of a set.
const DENSE_INDICES: u64 = 1 << 26;

/// The trials of one object and seed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
struct Indices {
    /// Bit `i % 64` of word `i / 64` is trial `i`.
    dense: Vec<u64>,
    sparse: BTreeSet<u64>,
}

impl Indices {
    fn contains(&self, index: u64) -> bool {
        if index < DENSE_INDICES {
            let word = (index / 64) as usize;
            self.dense
                .get(word)
                .is_some_and(|w| w & (1 << (index % 64)) != 0)
        } else {
            self.sparse.contains(&index)
        }
    }

    /// Adds `index`; whether it was new.
    fn insert(&mut self, index: u64) -> bool {
        if index < DENSE_INDICES {
            let word = (index / 64) as usize;
            if self.dense.len() <= word {
                self.dense.resize(word + 1, 0);
            }
            let bit = 1 << (index % 64);
            let new = self.dense[word] & bit == 0;
            self.dense[word] |= bit;
            new
        } else {
            self.sparse.insert(index)
        }
    }
}

/// A set of trials, each named by its object and [`TrialId`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TrialSet {
    by_object: BTreeMap<String, BTreeMap<u64, Indices>>,
    len: usize,
}

impl TrialSet {
    /// Whether trial `trial` of `object` is in the set.
    pub fn contains(&self, object: &str, trial: TrialId) -> bool {
        self.by_object
            .get(object)
            .and_then(|seeds| seeds.get(&trial.seed))
            .is_some_and(|i| i.contains(trial.index))
    }

    /// Adds trial `trial` of `object`; whether it was not in the set before.
    pub fn insert(&mut self, object: &str, trial: TrialId) -> bool {
        if !self.by_object.contains_key(object) {
            // Only a new object's name is copied, not every trial's.
            self.by_object.insert(object.to_string(), BTreeMap::new());
        }
        let new = self
            .by_object
            .get_mut(object)
            .is_some_and(|seeds| seeds.entry(trial.seed).or_default().insert(trial.index));
        self.len += usize::from(new);
        new
    }

    /// Number of trials in the set.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the set holds no trial.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(seed: u64, index: u64) -> TrialId {
        TrialId { seed, index }
    }

    #[test]
    fn holds_what_was_inserted_and_nothing_else() {
        let mut set = TrialSet::default();
        assert!(set.is_empty());
        for i in (0..500).step_by(3) {
            assert!(set.insert("mug", id(7, i)));
        }
        assert!(!set.insert("mug", id(7, 3)), "a repeat is not new");
        assert!(set.insert("mug", id(8, 1)));
        assert!(set.insert("can", id(7, 1)));
        assert!(set.insert("mug", id(7, u64::MAX)));
        assert_eq!(set.len(), 167 + 3);
        for i in 0..600 {
            assert_eq!(set.contains("mug", id(7, i)), i % 3 == 0 && i < 500, "{i}");
        }
        assert!(set.contains("mug", id(8, 1)) && !set.contains("mug", id(8, 0)));
        assert!(set.contains("can", id(7, 1)) && !set.contains("can", id(7, 0)));
        assert!(!set.contains("box", id(7, 0)));
        assert!(set.contains("mug", id(7, u64::MAX)) && !set.contains("mug", id(7, u64::MAX - 1)));
    }

    #[test]
    fn a_far_index_does_not_make_a_bitmap_that_long() {
        let mut set = TrialSet::default();
        set.insert("mug", id(1, DENSE_INDICES + 5));
        let indices = &set.by_object["mug"][&1];
        assert!(indices.dense.is_empty());
        assert_eq!(indices.sparse.len(), 1);
    }
}
