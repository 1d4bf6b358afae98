//! A merge of shards, and the end of a collection, hold a bounded number of trials in memory:
//! the peak of allocated bytes (counted by this binary's allocator) barely moves when the
//! trials grow fivefold, and within one row group it grows by a small share of a trial's
//! cells. One test in its own binary, so that no other test allocates meanwhile.
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use tactus_core::{GraspRecord, SensorScale, TactileArray, TactileFrame, TactileLayout};
use tactus_io::dataset::{self, DatasetMeta, IncrementalWriter};

mod common;

/// The system allocator, counting the bytes it holds and their peak.
struct Counting;

static HELD: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(n: usize) {
    let now = HELD.fetch_add(n, Ordering::Relaxed) + n;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is forwarded to the system allocator unchanged; the counters only
// observe it.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract is the system allocator's.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) };
        HELD.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as above.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            HELD.fetch_sub(layout.size(), Ordering::Relaxed);
            grew(new_size);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The peak of allocated bytes above those held before, while `f` runs.
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = HELD.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed) - before)
}

/// The records and metadata of a test: the small synthetic hand of `common`, or one with the
/// SDH's pads.
#[derive(Clone, Copy)]
enum Hand {
    Small,
    Wide,
}

/// Pads of the SDH's size: six of 6 x 14 cells (504 a trial).
fn wide_layouts() -> Vec<TactileLayout> {
    (0..6)
        .map(|k| TactileLayout {
            name: format!("pad{k}"),
            width: 6,
            length: 14,
            pitch: [0.0034, 0.0034],
            scale: SensorScale {
                newtons_per_count: 0.0005,
                max_count: 4095,
            },
        })
        .collect()
}

impl Hand {
    fn meta(self) -> DatasetMeta {
        let mut meta = common::meta("explore");
        if let Hand::Wide = self {
            meta.pads = wide_layouts();
        }
        meta
    }

    /// Trial `index`. A wide trial's pads read as a sensor's do: zero but for a patch of
    /// contact on some pads, of a few hundred distinct counts (the cells a real grasp leaves
    /// dark make a pad's column compress to a few bits a cell, which is what kept the writer's
    /// pages from being cut by their size).
    fn record(self, index: u64) -> GraspRecord {
        let mut r = common::record("mug", index);
        if let Hand::Wide = self {
            let arrays = wide_layouts()
                .iter()
                .enumerate()
                .map(|(k, l)| {
                    let cells = (0..l.cells() as u64)
                        .map(|c| {
                            let touched =
                                !(index + k as u64).is_multiple_of(3) && (c + index) % 7 < 2;
                            let mix = (index * 31 + c * 17 + k as u64 * 5) % 300;
                            if touched { (mix + 1) as f64 } else { 0.0 }
                        })
                        .collect();
                    TactileArray::from_cells(l.width, l.length, cells).unwrap()
                })
                .collect();
            r.tactile = TactileFrame { time: 0.0, arrays };
        }
        r
    }
}

fn shard_meta(hand: Hand, k: usize, n: usize) -> DatasetMeta {
    let mut meta = hand.meta();
    meta.collection[dataset::SHARD_KEY] = serde_json::json!({ "index": k, "count": n });
    meta
}

/// Three shards of `trials` trials of one object (trial `i` in shard `i % 3 + 1`), as
/// `sim collect --shard` writes them.
fn shards(dir: &Path, hand: Hand, trials: u64) -> Vec<PathBuf> {
    (1..=3)
        .map(|k| {
            let path = dir.join(format!("s{k}-{trials}.parquet"));
            let records: Vec<_> = (0..trials)
                .filter(|i| (i % 3) as usize + 1 == k)
                .map(|i| hand.record(i))
                .collect();
            dataset::write(&path, &shard_meta(hand, k, 3), &records).unwrap();
            path
        })
        .collect()
}

/// The peak bytes of merging three shards of `trials` trials.
fn merge_peak(dir: &Path, hand: Hand, trials: u64) -> usize {
    let shards = shards(dir, hand, trials);
    let out = dir.join(format!("merged-{trials}.parquet"));
    let (merged, peak) = peak_of(|| dataset::merge_shards(&out, &shards).unwrap());
    assert_eq!(merged.trials as u64, trials);
    peak
}

/// The peak bytes of finishing a collection of `trials` trials written as parts of 16.
fn finish_peak(dir: &Path, hand: Hand, trials: u64) -> usize {
    let out = dir.join(format!("collected-{trials}.parquet"));
    let mut w = IncrementalWriter::open(&out, hand.meta()).unwrap();
    let records: Vec<_> = (0..trials).map(|i| hand.record(i)).collect();
    for part in records.chunks(16) {
        w.append(part).unwrap();
    }
    drop(records);
    let (finished, peak) = peak_of(|| w.finish().unwrap());
    assert_eq!(finished.trials as u64, trials);
    peak
}

/// Bytes a trial more at the peak, from `small` to `large` trials, of a merge and of a
/// collection's end.
fn slopes(hand: Hand, small: u64, large: u64) -> (f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    let slope = |a: usize, b: usize| (b as f64 - a as f64) / (large - small) as f64;
    let (m_small, m_large) = (
        merge_peak(dir.path(), hand, small),
        merge_peak(dir.path(), hand, large),
    );
    let (f_small, f_large) = (
        finish_peak(dir.path(), hand, small),
        finish_peak(dir.path(), hand, large),
    );
    let file = std::fs::metadata(dir.path().join(format!("merged-{large}.parquet")))
        .unwrap()
        .len();
    eprintln!(
        "merge peak {m_small} -> {m_large} bytes, finish peak {f_small} -> {f_large} bytes \
         ({small} -> {large} trials); the merged file {file} bytes"
    );
    (slope(m_small, m_large), slope(f_small, f_large))
}

#[test]
fn merging_and_finishing_hold_the_same_memory_for_five_times_the_trials() {
    // Many row groups: the metadata of the row groups, which the footer needs, grows
    // (measured 30 to 50 bytes a trial here); a writer holding the whole file as one row
    // group grows by the rows' encoded pages (measured 975 bytes a trial).
    let (merge, finish) = slopes(Hand::Small, 2_000, 10_000);
    assert!(merge < 200.0, "merge: {merge} bytes a trial");
    assert!(finish < 200.0, "finish: {finish} bytes a trial");
    // Within one row group, with the SDH's 504 cells a trial: the row group's encoded pages,
    // which the writer holds until the group is full, grow (the merged file takes 350 bytes a
    // trial; measured 1140 bytes a trial for the merge, 820 for the end of a collection);
    // pages cut by their encoded size alone held every cell's dictionary index, 8 bytes, for
    // hundreds of trials (measured 5280 and 4040).
    let (merge, finish) = slopes(Hand::Wide, 200, 1_000);
    assert!(merge < 2_000.0, "merge: {merge} bytes a trial");
    assert!(finish < 2_000.0, "finish: {finish} bytes a trial");
}
