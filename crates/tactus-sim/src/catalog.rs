//! The object catalog: one TOML file an object under `assets/objects/` (format in that folder's
//! README). A user adds an object by adding a file; nothing here names a specific object.
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tactus_core::{Configuration, Pose};

use crate::error::SimError;
use crate::explore::ExplorationParams;

/// A primitive shape, sizes in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum Shape {
    /// Full extents along x, y, z.
    Box { size: [f64; 3] },
    /// Axis along z.
    Cylinder { radius: f64, height: f64 },
    /// Axis along z; `height` is the length of the cylindrical part (MuJoCo's convention is the
    /// half-length; the MJCF writer converts).
    Capsule { radius: f64, height: f64 },
    /// Semi-axes along x, y, z.
    Ellipsoid { radii: [f64; 3] },
}

impl Shape {
    /// Volume (m^3), for sharing the mass among parts.
    pub fn volume(&self) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Shape::Box { size } => size[0] * size[1] * size[2],
            Shape::Cylinder { radius, height } => PI * radius * radius * height,
            Shape::Capsule { radius, height } => {
                PI * radius * radius * height + 4.0 / 3.0 * PI * radius.powi(3)
            }
            Shape::Ellipsoid { radii } => 4.0 / 3.0 * PI * radii[0] * radii[1] * radii[2],
        }
    }

    /// Half-extents of the shape's axis-aligned bounding box in its own frame.
    pub fn half_extents(&self) -> Vector3<f64> {
        match *self {
            Shape::Box { size } => Vector3::new(size[0], size[1], size[2]) / 2.0,
            Shape::Cylinder { radius, height } => Vector3::new(radius, radius, height / 2.0),
            Shape::Capsule { radius, height } => {
                Vector3::new(radius, radius, height / 2.0 + radius)
            }
            Shape::Ellipsoid { radii } => Vector3::from(radii),
        }
    }

    /// Inertia of the solid shape of mass `m` about its centre, in its own frame (standard
    /// formulas; a capsule is taken as a cylinder of its full length, within a few percent).
    fn inertia(&self, m: f64) -> Matrix3<f64> {
        let d = match *self {
            Shape::Box { size } => {
                let [x, y, z] = size;
                [y * y + z * z, x * x + z * z, x * x + y * y].map(|v| m * v / 12.0)
            }
            Shape::Cylinder { radius, height } | Shape::Capsule { radius, height } => {
                let h = match self {
                    Shape::Capsule { .. } => height + 2.0 * radius,
                    _ => height,
                };
                let side = m * (3.0 * radius * radius + h * h) / 12.0;
                [side, side, m * radius * radius / 2.0]
            }
            Shape::Ellipsoid { radii } => {
                let [a, b, c] = radii;
                [b * b + c * c, a * a + c * c, a * a + b * b].map(|v| m * v / 5.0)
            }
        };
        Matrix3::from_diagonal(&Vector3::from(d))
    }

    fn check(&self) -> Result<(), String> {
        let dims: Vec<f64> = match *self {
            Shape::Box { size } => size.to_vec(),
            Shape::Cylinder { radius, height } | Shape::Capsule { radius, height } => {
                vec![radius, height]
            }
            Shape::Ellipsoid { radii } => radii.to_vec(),
        };
        match dims.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
            Some(d) => Err(format!("part dimension {d} must be a positive length")),
            None => Ok(()),
        }
    }
}

/// One primitive of a compound object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part {
    #[serde(flatten)]
    pub shape: Shape,
    /// Centre of the part in the object frame (m).
    pub pos: [f64; 3],
    /// Rotation of the part, x-y-z Euler angles in degrees.
    #[serde(default)]
    pub euler: [f64; 3],
}

impl Part {
    /// Orientation of the part in the object frame.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        let [x, y, z] = self.euler.map(f64::to_radians);
        UnitQuaternion::from_euler_angles(x, y, z)
    }
}

/// How the fingers are arranged for a grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fingers {
    /// Two opposed fingers (the SDH's fingers 1 and 3 at axis 0 = 90 degrees), thumb folded away:
    /// paper 001's grasps.
    Two,
    /// Thumb against fingers 1 and 3 (parallel): paper 002's grasps.
    Three,
}

/// A teacher's seed grasp, as written in the catalog.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedFile {
    pub name: String,
    pub point: [f64; 3],
    pub approach: [f64; 3],
    pub closing: [f64; 3],
    pub fingers: Fingers,
    pub configurations: Vec<Configuration>,
}

/// A validated seed grasp: where the fingers meet and how the hand is turned, in the object
/// frame. Which hand pose realises it is the hand model's business
/// ([`crate::hands::HandModel::palm_pose`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SeedGrasp {
    pub name: String,
    /// Where the fingers meet (m, object frame).
    pub point: Vector3<f64>,
    /// Unit direction the hand moves in to grasp (the hand's +z).
    pub approach: Vector3<f64>,
    /// Unit axis the fingers squeeze along, orthogonal to `approach`.
    pub closing: Vector3<f64>,
    pub fingers: Fingers,
    pub configurations: Vec<Configuration>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    name: String,
    description: String,
    source: String,
    mass: f64,
    com: [f64; 3],
    friction: f64,
    #[serde(default)]
    crush_force: Option<f64>,
    parts: Vec<Part>,
    seeds: Vec<SeedFile>,
    #[serde(default)]
    exploration: Option<ExplorationParams>,
    #[serde(default)]
    holster: Option<Holster>,
}

/// How a tool sits in a holster (paper 000): its lower end stands in a sleeve of this depth,
/// whose walls clear the tool's footprint by `clearance` on every side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Holster {
    /// Height of the sleeve's walls above its floor (m).
    pub depth: f64,
    /// Gap between the tool's footprint and each wall (m).
    pub clearance: f64,
}

/// A catalog object, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSpec {
    pub name: String,
    pub description: String,
    pub source: String,
    /// kg.
    pub mass: f64,
    /// Centre of mass in the object frame (m).
    pub com: Vector3<f64>,
    /// Sliding friction coefficient of the object's surface.
    pub friction: f64,
    /// Force (N) above which the object is damaged, for objects that can be crushed.
    pub crush_force: Option<f64>,
    pub parts: Vec<Part>,
    pub seeds: Vec<SeedGrasp>,
    /// This object's exploration spread, when it differs from the collection's.
    pub exploration: Option<ExplorationParams>,
    /// How the object sits in a holster, for tools.
    pub holster: Option<Holster>,
    /// The file the object came from.
    pub path: PathBuf,
}

fn bad(path: &Path, reason: impl Into<String>) -> SimError {
    SimError::File {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn unit(path: &Path, what: &str, v: [f64; 3]) -> Result<Vector3<f64>, SimError> {
    let v = Vector3::from(v);
    let n = v.norm();
    if !(n.is_finite() && n > 1e-9) {
        return Err(bad(path, format!("{what} {v:?} is not a direction")));
    }
    Ok(v / n)
}

impl ObjectSpec {
    /// Reads and validates one object file.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = fs::read_to_string(path).map_err(|e| bad(path, e.to_string()))?;
        Self::parse(&text, path)
    }

    /// Parses and validates an object from TOML text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SimError> {
        let f: ObjectFile = toml::from_str(text).map_err(|e| bad(path, e.to_string()))?;
        if let Some(stem) = path.file_stem().and_then(|s| s.to_str())
            && stem != f.name
        {
            return Err(bad(
                path,
                format!("name {:?} differs from the file name {stem:?}", f.name),
            ));
        }
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(bad(
                    path,
                    format!("{what} must be positive and finite, got {v}"),
                ))
            }
        };
        positive("mass", f.mass)?;
        positive("friction", f.friction)?;
        if let Some(c) = f.crush_force {
            positive("crush_force", c)?;
        }
        if f.friction > 3.0 {
            return Err(bad(
                path,
                format!("friction {} is not a physical coefficient", f.friction),
            ));
        }
        if f.parts.is_empty() {
            return Err(bad(path, "an object needs at least one part"));
        }
        for (i, p) in f.parts.iter().enumerate() {
            p.shape
                .check()
                .map_err(|r| bad(path, format!("part {}: {r}", i + 1)))?;
            if p.pos.iter().chain(&p.euler).any(|v| !v.is_finite()) {
                return Err(bad(
                    path,
                    format!("part {}: position or angle is not finite", i + 1),
                ));
            }
        }
        if f.com.iter().any(|v| !v.is_finite()) {
            return Err(bad(path, "com is not finite"));
        }
        let mut seeds = Vec::with_capacity(f.seeds.len());
        for s in &f.seeds {
            let approach = unit(path, &format!("seed {} approach", s.name), s.approach)?;
            let closing = unit(path, &format!("seed {} closing", s.name), s.closing)?;
            if approach.dot(&closing).abs() > 0.05 {
                return Err(bad(
                    path,
                    format!(
                        "seed {}: closing axis must be orthogonal to the approach",
                        s.name
                    ),
                ));
            }
            if s.configurations.is_empty() {
                return Err(bad(path, format!("seed {}: no configurations", s.name)));
            }
            if s.point.iter().any(|v| !v.is_finite()) {
                return Err(bad(path, format!("seed {}: point is not finite", s.name)));
            }
            let closing = (closing - approach * approach.dot(&closing)).normalize();
            seeds.push(SeedGrasp {
                name: s.name.clone(),
                point: Vector3::from(s.point),
                approach,
                closing,
                fingers: s.fingers,
                configurations: s.configurations.clone(),
            });
        }
        if seeds.is_empty() {
            return Err(bad(path, "an object needs at least one seed grasp"));
        }
        if let Some(e) = &f.exploration {
            e.validate().map_err(|r| bad(path, r))?;
        }
        if let Some(h) = &f.holster {
            positive("holster.depth", h.depth)?;
            positive("holster.clearance", h.clearance)?;
        }
        let spec = ObjectSpec {
            name: f.name,
            description: f.description,
            source: f.source,
            mass: f.mass,
            com: Vector3::from(f.com),
            friction: f.friction,
            crush_force: f.crush_force,
            parts: f.parts,
            seeds,
            exploration: f.exploration,
            holster: f.holster,
            path: path.to_path_buf(),
        };
        let (lo, hi) = spec.bounds(&UnitQuaternion::identity());
        let c = spec.com;
        if (0..3).any(|k| c[k] < lo[k] - 1e-9 || c[k] > hi[k] + 1e-9) {
            return Err(bad(
                path,
                format!("com {:?} lies outside the object", f.com),
            ));
        }
        Ok(spec)
    }

    /// Axis-aligned bounds of the object rotated by `r` (corners of each part's box), in a frame
    /// at the object origin.
    pub fn bounds(&self, r: &UnitQuaternion<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in &self.parts {
            let h = p.shape.half_extents();
            let rot = r * p.rotation();
            let centre = r * Vector3::from(p.pos);
            for corner in 0..8 {
                let s = Vector3::new(
                    if corner & 1 == 0 { -h.x } else { h.x },
                    if corner & 2 == 0 { -h.y } else { h.y },
                    if corner & 4 == 0 { -h.z } else { h.z },
                );
                let v = centre + rot * s;
                lo = lo.inf(&v);
                hi = hi.sup(&v);
            }
        }
        (lo, hi)
    }

    /// Horizontal bounds (x, y) of the parts of the standing object that reach below `z` (m,
    /// object frame): the footprint a holster's sleeve of that depth surrounds.
    pub fn footprint_below(&self, z: f64) -> ([f64; 2], [f64; 2]) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in &self.parts {
            let h = p.shape.half_extents();
            let rot = p.rotation();
            let centre = Vector3::from(p.pos);
            let corners: Vec<Vector3<f64>> = (0..8)
                .map(|c| {
                    let s = Vector3::new(
                        if c & 1 == 0 { -h.x } else { h.x },
                        if c & 2 == 0 { -h.y } else { h.y },
                        if c & 4 == 0 { -h.z } else { h.z },
                    );
                    centre + rot * s
                })
                .collect();
            if corners.iter().any(|v| v.z < z) {
                for v in &corners {
                    lo = [lo[0].min(v.x), lo[1].min(v.y)];
                    hi = [hi[0].max(v.x), hi[1].max(v.y)];
                }
            }
        }
        (lo, hi)
    }

    /// Full extents of the standing object's bounding box (m): the object-size features of the
    /// cross-object stability model.
    pub fn size(&self) -> Vector3<f64> {
        let (lo, hi) = self.bounds(&UnitQuaternion::identity());
        hi - lo
    }

    /// Inertia about the centre of mass, object frame: the parts as solids of one density,
    /// moved to the catalog's centre of mass (which may differ from the geometric one: liquid
    /// settles low).
    pub fn inertia(&self) -> Matrix3<f64> {
        let total_volume: f64 = self.parts.iter().map(|p| p.shape.volume()).sum();
        let mut inertia = Matrix3::zeros();
        for p in &self.parts {
            let m = self.mass * p.shape.volume() / total_volume;
            let r = p.rotation().to_rotation_matrix();
            let local = r.matrix() * p.shape.inertia(m) * r.matrix().transpose();
            let d = Vector3::from(p.pos) - self.com;
            inertia += local + m * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
        }
        inertia
    }

    /// The object's orientation on the table for `configuration` before the random heading:
    /// standing is the identity; lying turns the object onto its side so that `seed`'s approach
    /// points straight down (the seed is then a top-down grasp, as in papers 001 and 002).
    pub fn rest_orientation(
        &self,
        configuration: Configuration,
        seed: &SeedGrasp,
    ) -> UnitQuaternion<f64> {
        match configuration {
            Configuration::Standing => UnitQuaternion::identity(),
            Configuration::Lying => {
                // Object axes mapped to world axes: approach -> -z, object z -> +x.
                let a = seed.approach;
                let z = Vector3::z();
                let axis = (z - a * a.dot(&z)).try_normalize(1e-9).unwrap_or_else(|| {
                    // A top-down seed on a lying object: keep the object's x horizontal.
                    let x = Vector3::x();
                    (x - a * a.dot(&x)).normalize()
                });
                let third = a.cross(&axis);
                let object_basis = Matrix3::from_columns(&[a, axis, third]);
                let down: Vector3<f64> = -Vector3::z();
                let world_basis =
                    Matrix3::from_columns(&[down, Vector3::x(), down.cross(&Vector3::x())]);
                let rot = nalgebra::Rotation3::from_matrix_unchecked(
                    world_basis * object_basis.transpose(),
                );
                UnitQuaternion::from_rotation_matrix(&rot)
            }
        }
    }

    /// The pose of the object's origin resting on a table whose top is at `table_z`, with
    /// orientation `r` and its origin above `(x, y)`.
    pub fn resting_pose(&self, r: UnitQuaternion<f64>, x: f64, y: f64, table_z: f64) -> Pose {
        let (lo, _) = self.bounds(&r);
        Pose::new(Vector3::new(x, y, table_z - lo.z + 0.0005), r)
    }
}

/// All objects of a catalog directory, by name.
#[derive(Debug, Clone)]
pub struct Catalog {
    dir: PathBuf,
    objects: BTreeMap<String, ObjectSpec>,
}

impl Catalog {
    /// Loads every `*.toml` in `dir`. One bad file is an error naming it: a catalog is read
    /// whole or not at all.
    pub fn load(dir: &Path) -> Result<Self, SimError> {
        let entries = fs::read_dir(dir).map_err(|e| bad(dir, e.to_string()))?;
        let mut objects = BTreeMap::new();
        for entry in entries {
            let path = entry.map_err(|e| bad(dir, e.to_string()))?.path();
            if path.extension().and_then(|e| e.to_str()) != Some("toml") {
                continue;
            }
            let spec = ObjectSpec::load(&path)?;
            objects.insert(spec.name.clone(), spec);
        }
        if objects.is_empty() {
            return Err(bad(dir, "the catalog holds no object files (*.toml)"));
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            objects,
        })
    }

    /// The catalog shipped with Tactus (`assets/objects`).
    pub fn default_catalog() -> Result<Self, SimError> {
        Self::load(&crate::assets_dir().join("objects"))
    }

    /// The object called `name`.
    pub fn get(&self, name: &str) -> Result<&ObjectSpec, SimError> {
        self.objects
            .get(name)
            .ok_or_else(|| SimError::UnknownObject {
                name: name.to_string(),
                dir: self.dir.clone(),
                known: self.names().join(", "),
            })
    }

    /// Names of all objects, sorted.
    pub fn names(&self) -> Vec<String> {
        self.objects.keys().cloned().collect()
    }

    /// All objects, sorted by name.
    pub fn objects(&self) -> impl Iterator<Item = &ObjectSpec> {
        self.objects.values()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
name = "thing"
description = "d"
source = "s"
mass = 0.5
com = [0.0, 0.0, 0.05]
friction = 0.5
[[parts]]
shape = "box"
size = [0.06, 0.08, 0.1]
pos = [0.0, 0.0, 0.05]
[[seeds]]
name = "m"
point = [0.0, 0.0, 0.05]
approach = [-1.0, 0.0, 0.0]
closing = [0.0, 1.0, 0.0]
fingers = "two"
configurations = ["standing", "lying"]
"#;

    fn parse(text: &str) -> Result<ObjectSpec, SimError> {
        ObjectSpec::parse(text, Path::new("thing.toml"))
    }

    #[test]
    fn parses_and_derives_geometry() {
        let o = parse(GOOD).unwrap();
        assert!((o.size() - Vector3::new(0.06, 0.08, 0.1)).norm() < 1e-12);
        let i = o.inertia();
        assert!((i[(2, 2)] - 0.5 * (0.06f64.powi(2) + 0.08f64.powi(2)) / 12.0).abs() < 1e-12);
        let p = o.resting_pose(UnitQuaternion::identity(), 0.1, 0.0, 0.0);
        assert!((p.position().z - 0.0005).abs() < 1e-12);
    }

    #[test]
    fn lying_puts_the_seed_approach_downwards() {
        let o = parse(GOOD).unwrap();
        let r = o.rest_orientation(Configuration::Lying, &o.seeds[0]);
        let a = r * o.seeds[0].approach;
        assert!((a - (-Vector3::z())).norm() < 1e-9, "{a:?}");
        // The object's long axis lies horizontal.
        assert!((r * Vector3::z()).z.abs() < 1e-9);
    }

    #[test]
    fn bad_files_are_errors_that_say_why() {
        let cases = [
            (GOOD.replace("mass = 0.5", "mass = nan"), "mass"),
            (
                GOOD.replace("friction = 0.5", "friction = -1.0"),
                "friction",
            ),
            (
                GOOD.replace("size = [0.06, 0.08, 0.1]", "size = [0.06, 0.0, 0.1]"),
                "positive length",
            ),
            (
                GOOD.replace("closing = [0.0, 1.0, 0.0]", "closing = [-1.0, 0.0, 0.0]"),
                "orthogonal",
            ),
            (
                GOOD.replace("com = [0.0, 0.0, 0.05]", "com = [0.0, 0.0, 0.5]"),
                "outside",
            ),
            (
                GOOD.replace("name = \"thing\"", "name = \"other\""),
                "file name",
            ),
            (GOOD.replace("[[parts]]", "[[partz]]"), "unknown field"),
            ("mass = ".to_string(), "thing.toml"),
        ];
        for (text, needle) in cases {
            let err = parse(&text).unwrap_err().to_string();
            assert!(err.contains(needle), "{err:?} should mention {needle:?}");
        }
    }

    #[test]
    fn the_shipped_catalog_loads() {
        let c = Catalog::default_catalog().unwrap();
        for name in [
            "detergent_bottle",
            "coffee_pot",
            "box",
            "box_002",
            "oval_bottle",
            "cylindrical_bottle",
            "spray_bottle",
            "pringles_can",
            "milk_bottle",
            "money_box",
            "mug",
        ] {
            c.get(name).unwrap();
        }
        let err = c.get("teapot").unwrap_err().to_string();
        assert!(err.contains("detergent_bottle"), "{err}");
    }
}
