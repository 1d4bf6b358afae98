//! Reading tactile pads from the simulation: how the contact force MuJoCo resolves on a pad
//! becomes its cells' readings. Each hand's description picks one of two readouts
//! ([`Readout`]).
//!
//! MuJoCo makes only a few contact points between two geoms (a box on a box gives the corners
//! of the overlap), so contact points cannot be a pressure image. Both readouts therefore find
//! where the object presses the pad by rays: a ray from behind each sampling point along the pad
//! normal to the object measures how deep the object is in the pad's layer. Where the object is
//! in the layer's plane the point is pressed, where it curves or ends away it is not. So a flat
//! face presses a patch, a cylinder a strip, an edge a line, and the pressure follows the contact.
//!
//! **Elastic foundation** ([`Readout::Foundation`], the SDH's): the pad is a thin compliant layer
//! whose cells share the pad's normal force `F` like the independent springs of a Winkler
//! foundation: cell `k` carries `F · w_k / Σ w`, with `w_k` the cell's own indentation `d_k` plus
//! a reach `r` that stands for the cover's surface compliance. The cell values are newtons and
//! sum to the pad's contact force. When no ray finds the object although the pad is in contact
//! (an edge-on or rim contact, where the object touches the pad's border or meets it at an
//! angle), each contact point's force is spread over the contact patch around it, a disc of
//! `patch_radius` centred on the point (held within the cells, so a contact on a pad's rounded
//! edge presses its border cells): a cell takes the share of the disc's on-pad area that it
//! covers ([`spread_over_patch`]).
//!
//! **Elastic layer** ([`Readout::Layer`], for sensors under a thick rubber cast such as the
//! TakkTile): the sensors sit at the base of the pad's rubber, at depth `h` (the pad geom's
//! thickness) below the surface the object presses. The surface load is the rays' indentation
//! imprint, sampled finer than `h`, carrying the pad's force `F` (or, where no ray sees the
//! object, MuJoCo's contact points with their forces). It reaches the sensors' plane as the
//! vertical stress Boussinesq (1885) gives under a point load `P` on an elastic half-space,
//! `σ_z = 3 P h³ / (2 π R⁵)` with `R² = r² + h²`, and each cell reads the load through its own
//! footprint at that depth ([`footprint_share`], the integral in closed form). So a contact
//! between two sensors is felt by both, one beyond the last sensor by it in part, a reading
//! changes continuously as a contact moves, and the cells no longer sum to `F`: the load through
//! rubber that has no sensor under it is not felt, as on the real pad.
//!
//! A tactile array may be made of several pad geoms (a ReFlex finger's proximal, distal and
//! side sensors): each geom's cells share that geom's contact force, and the array's cells are
//! the geoms' cells in order.
use serde::{Deserialize, Serialize};
use tactus_core::{TactileArray, TactileFrame};

use crate::hands::{PadModel, PadSegment};
use crate::mjcf::OBJECT_GROUP;
use crate::scene::{Data, SegmentIndex};

/// Parameters of the pad model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TactileParams {
    /// How far behind the pad's outer face the rays start (m); larger than any indentation.
    pub probe_depth: f64,
    /// How the pad's force becomes its cells' readings.
    pub readout: Readout,
}

/// How a pad's contact force becomes its cells' readings (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Readout {
    /// The cells share the pad's force like the springs of a Winkler foundation.
    Foundation {
        /// Indentation reach of the cover (m): a cell this close to the object, without
        /// touching, still carries load through the elastomer (each hand's description gives
        /// its value and why).
        reach: f64,
        /// Radius of the contact patch a point contact spreads over when no ray finds the
        /// object (m).
        patch_radius: f64,
    },
    /// The sensors lie at the base of the pad's rubber, as deep as the pad geom is thick, and
    /// read the surface load through it as Boussinesq's half-space gives it.
    Layer,
}

/// The finest spacing of the surface-load samples of [`Readout::Layer`], as a fraction of the
/// layer's thickness: the stress kernel's width is about the thickness, so a third of it
/// resolves it.
const LAYER_SAMPLE_FRACTION: f64 = 1.0 / 3.0;
/// At most this many surface-load samples along each side of a cell.
const LAYER_MAX_SAMPLES: usize = 8;

/// Allocation-free reader of a hand's pads.
#[derive(Debug, Clone)]
pub struct TactileReader {
    params: TactileParams,
    /// Cell counts of the hand's tactile arrays, in order.
    arrays: Vec<(usize, usize)>,
    /// Every pad geom with its cells' layout and where its cells go.
    segments: Vec<(PadSegment, SegmentIndex)>,
    segment_of_geom: Vec<Option<u16>>,
    totals: Vec<f64>,
    group: [u8; 6],
    /// Surface-load samples a cell takes across and along, per segment ([1, 1] for the
    /// foundation readout, which samples each cell at its centre).
    samples: Vec<[usize; 2]>,
    /// The layer readout's surface load: (across, along, weight) of each pressed sample.
    loads: Vec<[f64; 3]>,
}

/// A pad geom's frame in the world: its centre and its axes.
struct PadFrame {
    pos: [f64; 3],
    /// Outward normal, across and along the pad.
    axes: [[f64; 3]; 3],
}

impl PadFrame {
    fn of(data: &Data, geom: usize) -> Self {
        let pos = data.geom_xpos()[geom];
        let mat = data.geom_xmat()[geom];
        // Columns of the row-major rotation: pad x (outward normal), y (across), z (along).
        let axis = |c: usize| [mat[c], mat[3 + c], mat[6 + c]];
        Self {
            pos,
            axes: [axis(0), axis(1), axis(2)],
        }
    }

    /// The across and along coordinates of world point `p` (m from the pad's centre).
    fn project(&self, p: &[f64; 3]) -> [f64; 2] {
        let d = [0, 1, 2].map(|r| p[r] - self.pos[r]);
        let dot = |a: &[f64; 3]| d[0] * a[0] + d[1] * a[1] + d[2] * a[2];
        [dot(&self.axes[1]), dot(&self.axes[2])]
    }
}

/// Centre of cell `i` of `n` at `pitch` (m from the row's centre).
fn cell_centre(i: usize, n: usize, pitch: f64) -> f64 {
    (i as f64 - (n - 1) as f64 / 2.0) * pitch
}

impl TactileReader {
    /// A reader for the tactile arrays `pads` (in reading order), whose geoms are `segments`
    /// (in the order of the pads' segments, as [`crate::scene::SceneIndex`] lists them).
    pub fn new(
        params: TactileParams,
        pads: &[PadModel],
        segments: &[SegmentIndex],
        segment_of_geom: Vec<Option<u16>>,
    ) -> Self {
        let mut group = [0u8; 6];
        group[OBJECT_GROUP] = 1;
        let models = pads.iter().flat_map(|p| p.segments.iter().cloned());
        let segments: Vec<_> = models.zip(segments.iter().copied()).collect();
        let samples: Vec<[usize; 2]> = segments
            .iter()
            .map(|(seg, index)| match params.readout {
                Readout::Foundation { .. } => [1, 1],
                Readout::Layer => {
                    let spacing = 2.0 * index.half_thickness * LAYER_SAMPLE_FRACTION;
                    seg.pitch
                        .map(|p| ((p / spacing).ceil() as usize).clamp(1, LAYER_MAX_SAMPLES))
                }
            })
            .collect();
        let most = segments
            .iter()
            .zip(&samples)
            .map(|((seg, _), [a, b])| seg.width * seg.length * a * b)
            .max()
            .unwrap_or(0);
        Self {
            params,
            arrays: pads.iter().map(|p| (p.width, p.length)).collect(),
            totals: vec![0.0; segments.len()],
            segments,
            segment_of_geom,
            group,
            samples,
            loads: vec![[0.0; 3]; most],
        }
    }

    fn segment_of(&self, geom: i32) -> Option<usize> {
        usize::try_from(geom)
            .ok()
            .and_then(|g| self.segment_of_geom.get(g).copied().flatten())
            .map(usize::from)
    }

    /// Total contact normal force on each pad geom (N), from MuJoCo's contacts.
    fn contact_totals(&mut self, data: &Data) {
        self.totals.iter_mut().for_each(|t| *t = 0.0);
        for (i, c) in data.contact().iter().enumerate() {
            for g in [c.geom1, c.geom2] {
                if let Some(k) = self.segment_of(g) {
                    self.totals[k] += data.contact_force(i)[0].max(0.0);
                }
            }
        }
    }

    /// How deep the object is in segment `index`'s layer under the point (`u` across, `v`
    /// along) of the pad face: the ray's indentation (m, negative when the object is off the
    /// face), or `None` when the ray finds no object.
    fn indentation(
        &self,
        data: &mut Data,
        frame: &PadFrame,
        index: &SegmentIndex,
        [u, v]: [f64; 2],
    ) -> Option<f64> {
        let [normal, across, along] = &frame.axes;
        let back = index.half_thickness - self.params.probe_depth;
        let p = [0, 1, 2].map(|c| frame.pos[c] + back * normal[c] + u * across[c] + v * along[c]);
        let (hit, dist) = data.ray(&p, normal, Some(&self.group), false, None, None);
        (hit.is_some() && dist >= 0.0).then_some(self.params.probe_depth - dist)
    }

    /// Fills `frame` (shaped by the hand's layouts) with every cell's normal force in newtons.
    pub fn read(&mut self, data: &mut Data, frame: &mut TactileFrame) {
        frame.time = data.time();
        self.contact_totals(data);
        for a in &mut frame.arrays {
            a.cells_mut().iter_mut().for_each(|c| *c = 0.0);
        }
        for k in 0..self.segments.len() {
            let total = self.totals[k];
            if total <= 0.0 {
                continue;
            }
            let (seg, index) = &self.segments[k];
            let n = seg.width * seg.length;
            let cells = &mut frame.arrays[index.pad].cells_mut()[index.first_cell..][..n];
            match self.params.readout {
                Readout::Foundation {
                    reach,
                    patch_radius,
                } => self.foundation(data, k, total, [reach, patch_radius], cells),
                Readout::Layer => {
                    let pressed = self.surface_load(data, k);
                    self.layer(data, k, total, pressed, cells);
                }
            }
        }
    }

    /// The foundation readout of segment `k`, whose contact force is `total`.
    fn foundation(
        &self,
        data: &mut Data,
        k: usize,
        total: f64,
        [reach, patch_radius]: [f64; 2],
        cells: &mut [f64],
    ) {
        let (seg, index) = &self.segments[k];
        let pad = PadFrame::of(data, index.geom);
        let mut sum = 0.0;
        for j in 0..seg.length {
            let v = cell_centre(j, seg.length, seg.pitch[1]);
            for i in 0..seg.width {
                let u = cell_centre(i, seg.width, seg.pitch[0]);
                if let Some(d) = self.indentation(data, &pad, index, [u, v]) {
                    let w = (d + reach).max(0.0);
                    cells[j * seg.width + i] = w;
                    sum += w;
                }
            }
        }
        if sum > 0.0 {
            cells.iter_mut().for_each(|c| *c *= total / sum);
            return;
        }
        // No ray sees the object: each contact's force over its patch.
        self.for_each_contact(data, k, &pad, |at, force| {
            spread_over_patch(seg, at, force, patch_radius, cells);
        });
    }

    /// Calls `f(at, force)` for every contact on segment `k`, `at` its across and along
    /// coordinates on the pad.
    fn for_each_contact(
        &self,
        data: &Data,
        k: usize,
        pad: &PadFrame,
        mut f: impl FnMut([f64; 2], f64),
    ) {
        for (ci, c) in data.contact().iter().enumerate() {
            let on_segment = [c.geom1, c.geom2]
                .iter()
                .any(|&g| self.segment_of(g) == Some(k));
            if on_segment {
                f(pad.project(&c.pos), data.contact_force(ci)[0].max(0.0));
            }
        }
    }

    /// Samples segment `k`'s surface load for the layer readout into `self.loads`: every
    /// sample point the object presses, with its indentation. Returns how many.
    fn surface_load(&mut self, data: &mut Data, k: usize) -> usize {
        let (seg, index) = &self.segments[k];
        let pad = PadFrame::of(data, index.geom);
        let [na, nb] = self.samples[k];
        let mut loads = std::mem::take(&mut self.loads);
        let mut pressed = 0;
        for j in 0..seg.length * nb {
            let v = cell_centre(j, seg.length * nb, seg.pitch[1] / nb as f64);
            for i in 0..seg.width * na {
                let u = cell_centre(i, seg.width * na, seg.pitch[0] / na as f64);
                if let Some(d) = self.indentation(data, &pad, index, [u, v])
                    && d > 0.0
                {
                    loads[pressed] = [u, v, d];
                    pressed += 1;
                }
            }
        }
        self.loads = loads;
        pressed
    }

    /// The layer readout of segment `k`, whose contact force is `total`, from the first
    /// `pressed` samples of `self.loads` (or from the contact points when there are none).
    fn layer(&self, data: &Data, k: usize, total: f64, pressed: usize, cells: &mut [f64]) {
        let (seg, index) = &self.segments[k];
        let depth = 2.0 * index.half_thickness;
        let loads = &self.loads[..pressed];
        let sum: f64 = loads.iter().map(|l| l[2]).sum();
        let mut press = |at: [f64; 2], force: f64| {
            for j in 0..seg.length {
                let v = cell_centre(j, seg.length, seg.pitch[1]) - at[1];
                let along = [v - seg.pitch[1] / 2.0, v + seg.pitch[1] / 2.0];
                for i in 0..seg.width {
                    let u = cell_centre(i, seg.width, seg.pitch[0]) - at[0];
                    let across = [u - seg.pitch[0] / 2.0, u + seg.pitch[0] / 2.0];
                    cells[j * seg.width + i] += force * footprint_share(across, along, depth);
                }
            }
        };
        if sum > 0.0 {
            for l in loads {
                press([l[0], l[1]], total * l[2] / sum);
            }
        } else {
            let pad = PadFrame::of(data, index.geom);
            self.for_each_contact(data, k, &pad, press);
        }
    }

    /// A zero frame shaped for this reader's pads.
    pub fn frame(&self) -> TactileFrame {
        TactileFrame {
            time: 0.0,
            arrays: self
                .arrays
                .iter()
                .map(|&(w, l)| TactileArray::zeros(w, l))
                .collect(),
        }
    }
}

/// The share of a point load on the surface of an elastic half-space that passes through the
/// rectangle `across` x `along` (m, relative to the load's point) at `depth` below it:
/// Boussinesq's vertical stress `3 h³ / (2 π R⁵)` integrated over the rectangle, in closed form
/// (Newmark's corner factor, by superposing four corner rectangles). The plane at any depth
/// carries the whole load: the shares of rectangles tiling it add up to one.
pub fn footprint_share(across: [f64; 2], along: [f64; 2], depth: f64) -> f64 {
    let corner = |a: f64, b: f64| a.signum() * b.signum() * quadrant(a.abs(), b.abs(), depth);
    corner(across[1], along[1]) - corner(across[0], along[1]) - corner(across[1], along[0])
        + corner(across[0], along[0])
}

/// The share of a point load through the quadrant `[0, a] x [0, b]` beside the point, at
/// depth `h` (a quarter for an infinite quadrant).
fn quadrant(a: f64, b: f64, h: f64) -> f64 {
    if a <= 0.0 || b <= 0.0 {
        return 0.0;
    }
    let r = (a * a + b * b + h * h).sqrt();
    let ab = a * b;
    ((ab / (h * r)).atan() + ab * h / r * (1.0 / (a * a + h * h) + 1.0 / (b * b + h * h)))
        / (2.0 * std::f64::consts::PI)
}

/// Sub-samples a cell takes along each side when its overlap with a patch is measured.
const PATCH_SAMPLES: usize = 4;

/// Adds `force`, applied at `at` (the pad's across and along coordinates from its centre, m,
/// held within the cells' span), to `cells` (row-major, `seg.width` x `seg.length` at
/// `seg.pitch`), spread uniformly over the part of a disc of `radius` that lies on the cells: a
/// cell takes `force` times its share of that area, measured on a `PATCH_SAMPLES`^2 grid of
/// points per cell. The shares add up to one. A disc too small for the grid puts the force on
/// the cell under the point.
pub fn spread_over_patch(
    seg: &PadSegment,
    at: [f64; 2],
    force: f64,
    radius: f64,
    cells: &mut [f64],
) {
    let [pu, pv] = seg.pitch;
    let (hu, hv) = (seg.width as f64 * pu / 2.0, seg.length as f64 * pv / 2.0);
    let at = [at[0].clamp(-hu, hu), at[1].clamp(-hv, hv)];
    // Cell (i, j) spans [(i - (w - 1) / 2 - 1/2) pu, ... + pu) across, likewise along.
    let (ci, cj) = (
        at[0] / pu + (seg.width - 1) as f64 / 2.0,
        at[1] / pv + (seg.length - 1) as f64 / 2.0,
    );
    let (ri, rj) = (
        (radius / pu).ceil() as i64 + 1,
        (radius / pv).ceil() as i64 + 1,
    );
    let (i0, j0) = (ci.round() as i64, cj.round() as i64);
    let r2 = radius * radius;
    let n = PATCH_SAMPLES as f64;
    let mut inside_all = 0usize;
    // Two passes over the cells the disc reaches: its samples on the pad, then each cell's
    // share of them (allocation-free).
    for pass in 0..2 {
        for j in j0 - rj..=j0 + rj {
            for i in i0 - ri..=i0 + ri {
                let mut inside = 0usize;
                for b in 0..PATCH_SAMPLES {
                    let v = (j as f64 - cj - 0.5 + (b as f64 + 0.5) / n) * pv;
                    for a in 0..PATCH_SAMPLES {
                        let u = (i as f64 - ci - 0.5 + (a as f64 + 0.5) / n) * pu;
                        inside += usize::from(u * u + v * v <= r2);
                    }
                }
                let on_pad =
                    (0..seg.width as i64).contains(&i) && (0..seg.length as i64).contains(&j);
                if !on_pad || inside == 0 {
                    continue;
                }
                if pass == 0 {
                    inside_all += inside;
                } else {
                    cells[j as usize * seg.width + i as usize] +=
                        force * inside as f64 / inside_all as f64;
                }
            }
        }
        if pass == 0 && inside_all == 0 {
            // A patch smaller than the sampling: the cell under the point.
            let i = i0.clamp(0, seg.width as i64 - 1) as usize;
            let j = j0.clamp(0, seg.length as i64 - 1) as usize;
            cells[j * seg.width + i] += force;
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An SDH proximal pad: 6 x 14 cells at 3.4 mm.
    fn dsa() -> PadSegment {
        PadSegment {
            geom: "pad".into(),
            width: 6,
            length: 14,
            pitch: [0.0034, 0.0034],
            edges: vec![],
        }
    }

    /// Boussinesq's vertical stress at depth `h`, per newton of surface load, integrated over
    /// the rectangle by the midpoint rule on a fine grid.
    fn share_by_quadrature(across: [f64; 2], along: [f64; 2], h: f64) -> f64 {
        let n = 400;
        let (du, dv) = (
            (across[1] - across[0]) / n as f64,
            (along[1] - along[0]) / n as f64,
        );
        let mut sum = 0.0;
        for i in 0..n {
            let u = across[0] + (i as f64 + 0.5) * du;
            for j in 0..n {
                let v = along[0] + (j as f64 + 0.5) * dv;
                let r2 = u * u + v * v + h * h;
                sum += 3.0 * h.powi(3) / (2.0 * std::f64::consts::PI * r2.powf(2.5));
            }
        }
        sum * du * dv
    }

    #[test]
    fn the_footprint_share_is_boussinesqs_stress_integrated_over_the_footprint() {
        let h = 0.004;
        for (across, along) in [
            ([-0.007, 0.007], [-0.004, 0.004]),
            ([-0.007, 0.007], [0.002, 0.010]),
            ([0.001, 0.006], [0.003, 0.005]),
            ([-0.020, -0.001], [-0.003, 0.012]),
        ] {
            let exact = footprint_share(across, along, h);
            let numeric = share_by_quadrature(across, along, h);
            assert!(
                (exact - numeric).abs() < 1e-4,
                "{across:?} x {along:?}: {exact} against {numeric}"
            );
            assert!(exact > 0.0 && exact < 1.0);
        }
        // A plane at depth carries the whole load: a wide enough rectangle takes nearly all of
        // it, and a tiling's shares add up however the load sits in it.
        assert!((footprint_share([-1.0, 1.0], [-1.0, 1.0], h) - 1.0).abs() < 1e-6);
        let at = [0.0013, -0.0021];
        let mut tiled = 0.0;
        for i in -40..40 {
            for j in -40..40 {
                let u = i as f64 * 0.014 - at[0];
                let v = j as f64 * 0.008 - at[1];
                tiled += footprint_share([u, u + 0.014], [v, v + 0.008], h);
            }
        }
        assert!((tiled - 1.0).abs() < 1e-3, "{tiled}");
    }

    #[test]
    fn under_thicker_rubber_a_load_spreads_wider() {
        // A load on the middle of a 14 x 8 mm TakkTile footprint: the cell under it takes most
        // of it through 4 mm of rubber, less through 8 mm, and its neighbour the rest.
        let centre = |h: f64| footprint_share([-0.007, 0.007], [-0.004, 0.004], h);
        let next = |h: f64| footprint_share([-0.007, 0.007], [0.004, 0.012], h);
        assert!(
            centre(0.004) > 0.7 && centre(0.004) < 0.95,
            "{}",
            centre(0.004)
        );
        assert!(centre(0.008) < centre(0.004) - 0.15);
        assert!(next(0.008) > next(0.004));
        // The same load beyond the last sensor is felt less the further it is.
        let beyond = |d: f64| footprint_share([-0.007, 0.007], [-0.004 - d, 0.004 - d], 0.004);
        let felt: Vec<f64> = [0.004, 0.006, 0.008, 0.012].map(beyond).to_vec();
        assert!(felt.windows(2).all(|w| w[1] < w[0]), "{felt:?}");
        assert!(
            felt[0] > 0.3 && felt[0] < 0.5,
            "a load at the footprint's edge: {felt:?}"
        );
    }

    #[test]
    fn a_load_sliding_along_a_strip_of_sensors_changes_every_reading_continuously() {
        // Five 8 mm sensors under 4 mm of rubber; a load moves in 0.1 mm steps from beyond one
        // end to beyond the other. No sensor jumps (the foundation's patch fallback moves the
        // whole force from cell to cell), and the sum follows the sensors' coverage.
        let h = 0.004;
        let read = |at: f64| -> [f64; 5] {
            std::array::from_fn(|j| {
                let v = (j as f64 - 2.0) * 0.008 - at;
                footprint_share([-0.007, 0.007], [v - 0.004, v + 0.004], h)
            })
        };
        let mut last = read(-0.030);
        for k in 1..=600 {
            let at = -0.030 + k as f64 * 0.0001;
            let now = read(at);
            for j in 0..5 {
                assert!(
                    (now[j] - last[j]).abs() < 0.02,
                    "sensor {j} jumps at {at}: {last:?} -> {now:?}"
                );
            }
            let sum: f64 = now.iter().sum();
            assert!(sum < 1.0);
            if at.abs() < 0.012 {
                assert!(
                    sum > 0.8,
                    "over the sensors most of the load is felt: {at} {sum}"
                );
            }
            last = now;
        }
    }

    #[test]
    fn a_point_in_the_middle_spreads_its_whole_force_over_a_disc_of_cells() {
        let seg = dsa();
        let mut cells = vec![0.0; 84];
        spread_over_patch(&seg, [0.0017, 0.0017], 10.0, 0.005, &mut cells);
        let total: f64 = cells.iter().sum();
        assert!((total - 10.0).abs() < 1e-9, "{total}");
        let lit = cells.iter().filter(|&&c| c > 0.0).count();
        assert!(lit >= 8, "a 5 mm patch covers several 3.4 mm cells: {lit}");
        let top = cells.iter().copied().fold(0.0, f64::max);
        // A cell covers 11.6 mm^2 of the 78.5 mm^2 disc: about 15%.
        assert!(top < 0.2 * 10.0, "{top}");
    }

    #[test]
    fn an_edge_on_contact_lights_a_line_of_cells_not_one() {
        let seg = dsa();
        let mut cells = vec![0.0; 84];
        // An edge across the pad at 10 mm along, resolved by MuJoCo into points along it.
        for u in [-0.008, -0.004, 0.0, 0.004, 0.008] {
            spread_over_patch(&seg, [u, 0.010], 2.0, 0.005, &mut cells);
        }
        let row = |j: usize| {
            cells[j * 6..(j + 1) * 6]
                .iter()
                .filter(|&&c| c > 0.0)
                .count()
        };
        let rows_lit: Vec<usize> = (0..14).filter(|&j| row(j) > 0).collect();
        let j_edge = (0.010 / 0.0034 + 6.5f64).round() as usize;
        assert_eq!(
            row(j_edge),
            6,
            "the edge's row is lit across the pad: {cells:?}"
        );
        assert!(
            rows_lit.len() <= 4,
            "a line, not a patch: rows {rows_lit:?}"
        );
        let top = cells.iter().copied().fold(0.0, f64::max);
        assert!(top < 0.25 * 10.0, "no cell carries the edge's force: {top}");
    }

    #[test]
    fn a_rim_contact_never_puts_more_than_its_share_into_one_cell() {
        let seg = dsa();
        let r = 0.005;
        let disc = std::f64::consts::PI * r * r;
        let cell = 0.0034 * 0.0034;
        let (half_w, half_l) = (3.0 * 0.0034, 7.0 * 0.0034);
        // At a side the patch's on-pad half, at a corner its quarter, is shared: no cell takes
        // more than its area's part of it (with the sampling's slack).
        for (at, on_pad) in [
            ([half_w, 0.0], 0.5),
            ([half_w + 0.001, 0.0], 0.5),
            ([0.0, -half_l - 0.002], 0.5),
            ([half_w, half_l], 0.25),
            ([-half_w, -half_l], 0.25),
        ] {
            let mut cells = vec![0.0; 84];
            spread_over_patch(&seg, at, 1.0, r, &mut cells);
            let top = cells.iter().copied().fold(0.0, f64::max);
            let share = cell / (on_pad * disc);
            assert!(top <= share * 1.15, "{at:?}: {top} > {share}");
            let lit = cells.iter().filter(|&&c| c > 0.0).count();
            assert!(lit >= 3, "{at:?}: {lit} cells");
            let total: f64 = cells.iter().sum();
            assert!(
                (total - 1.0).abs() < 1e-12,
                "{at:?}: the pad's force is kept: {total}"
            );
        }
    }

    #[test]
    fn a_sensor_wider_than_the_patch_takes_the_whole_force() {
        // A ReFlex TakkTile: one sensor 14 mm across, 8 mm pitch along.
        let seg = PadSegment {
            geom: "pad".into(),
            width: 1,
            length: 5,
            pitch: [0.014, 0.008],
            edges: vec![],
        };
        let mut cells = vec![0.0; 5];
        spread_over_patch(&seg, [0.0, 0.0], 3.0, 0.003, &mut cells);
        assert!((cells[2] - 3.0).abs() < 1e-12, "{cells:?}");
    }
}
