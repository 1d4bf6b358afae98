//! Scenes through MuJoCo's model editor (mjSpec).
//!
//! Scenes are built, not hand-written: the hand's own MJCF is loaded into a spec, the table,
//! the extra surfaces and the catalog object are added to it as spec elements, and the physics
//! options are set on it, shared by every experiment (one world, documented once, never tuned
//! per model). Nothing is formatted into XML text, so names from users' files need no escaping;
//! the spec's own XML is what `--mjcf` writes.
use mujoco_rs::prelude::{MjSpec, MjtBias, MjtCone, MjtDyn, MjtGeomBase, MjtIntegrator, SpecItem};
use mujoco_rs::wrappers::mj_editing::MjtLimited;
use serde::{Deserialize, Serialize};

use crate::catalog::{ObjectSpec, Shape};
use crate::error::SimError;
use crate::hands::HandModel;

/// Physics options shared by all scenes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldOptions {
    /// Physics time step (s).
    pub timestep: f64,
    /// Friction of the table top (varnished wood against the objects' materials).
    pub table_friction: f64,
    /// The shape of the contacts' friction cones.
    pub cone: FrictionCone,
    /// MuJoCo's `impratio`: how much stiffer the friction dimensions of a contact are than its
    /// normal (MuJoCo XML reference, `option/impratio`). Higher values let a held object creep
    /// less under a steady load; 10 is the value every experiment was made with.
    pub impratio: f64,
}

/// The `impratio` of every experiment: friction ten times stiffer than the normal, which keeps
/// a grasped object from creeping out of soft elliptic-cone contacts (MuJoCo's documentation
/// recommends raising it above its default of 1 for grasping).
pub const DEFAULT_IMPRATIO: f64 = 10.0;

impl Default for WorldOptions {
    fn default() -> Self {
        Self {
            timestep: 0.002,
            table_friction: 0.5,
            cone: FrictionCone::default(),
            impratio: DEFAULT_IMPRATIO,
        }
    }
}

/// How MuJoCo bounds a contact's friction by its normal force.
///
/// Elliptic cones are Coulomb's law itself and the default of every experiment. The pyramidal
/// cone (its edges at the friction limit along each tangent axis, so it holds less friction
/// between them) is a linear approximation that spares the solver the cones' Hessian update,
/// the largest single cost of a grasp's step; it changes the physics a little, so it is a
/// switch to measure, not a free speed-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionCone {
    #[default]
    Elliptic,
    Pyramidal,
}

impl FrictionCone {
    /// Whether this is the default cone (configurations leave it out when they serialise).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    fn mujoco(self) -> MjtCone {
        match self {
            Self::Elliptic => MjtCone::mjCONE_ELLIPTIC,
            Self::Pyramidal => MjtCone::mjCONE_PYRAMIDAL,
        }
    }
}

/// Body name of the object in every scene.
pub const OBJECT_BODY: &str = "object";
/// Free joint of the object.
pub const OBJECT_JOINT: &str = "object_joint";
/// Radius (m) of the contact patch a rubber pad makes: the soft-finger contact's torsional
/// friction coefficient is the sliding one times this (MuJoCo `condim="4"`, set on the object
/// geoms because their priority makes their contact parameters the ones used). A
/// point contact of `condim="3"` cannot resist twisting, so a cylinder pinched between two
/// flat pads would pivot freely; a 20 mm silicone pad pressed on a curved surface makes a patch
/// of a few millimetres.
pub const PAD_PATCH_RADIUS: f64 = 0.005;

/// The table top's geom in every scene.
pub const TABLE_GEOM: &str = "table";
/// Geom group of object geoms: the tactile rays see only this group.
pub const OBJECT_GROUP: usize = 2;

/// Adds a catalog object to the world as a free body. Geoms carry the object's friction with
/// priority over the hand's and the table's, so contact friction is the object's; the inertia is
/// given explicitly (catalog mass and centre of mass).
fn add_object(spec: &mut MjSpec, object: &ObjectSpec) {
    let i = object.inertia();
    let body = spec
        .world_body_mut()
        .add_body()
        .with_name(OBJECT_BODY)
        .with_pos([0.0; 3])
        .with_mass(object.mass)
        .with_ipos([object.com.x, object.com.y, object.com.z])
        .with_fullinertia([
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)],
        ])
        .with_explicitinertial(true);
    body.add_free_joint().with_name(OBJECT_JOINT);
    for (k, p) in object.parts.iter().enumerate() {
        let (ty, size) = match p.shape {
            Shape::Box { size } => (
                MjtGeomBase::mjGEOM_BOX,
                [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0],
            ),
            Shape::Cylinder { radius, height } => {
                (MjtGeomBase::mjGEOM_CYLINDER, [radius, height / 2.0, 0.0])
            }
            Shape::Capsule { radius, height } => {
                (MjtGeomBase::mjGEOM_CAPSULE, [radius, height / 2.0, 0.0])
            }
            Shape::Ellipsoid { radii } => (MjtGeomBase::mjGEOM_ELLIPSOID, radii),
        };
        let q = p.rotation();
        let geom = body
            .add_geom()
            .with_name(&format!("object_part{k}"))
            .with_type(ty)
            .with_size(size)
            .with_pos(p.pos)
            .with_quat([q.w, q.i, q.j, q.k])
            .with_group(OBJECT_GROUP as i32)
            .with_contype(2)
            .with_conaffinity(15)
            .with_condim(4)
            .with_priority(1)
            .with_friction([object.friction, object.friction * PAD_PATCH_RADIUS, 0.0001])
            .with_rgba([0.85, 0.55, 0.2, 1.0]);
        geom.solref_mut()[..2].copy_from_slice(&[0.004, 1.0]);
        geom.solimp_mut()[..3].copy_from_slice(&[0.95, 0.99, 0.001]);
    }
}

/// Adds a static box to the world: collision bit 1 (hand links and objects touch it), no
/// affinity of its own, point contacts with the given sliding friction.
fn add_static_box(spec: &mut MjSpec, name: &str, half: [f64; 3], pos: [f64; 3], friction: f64) {
    let rgba = if name == TABLE_GEOM {
        [0.55, 0.42, 0.3, 1.0]
    } else {
        [0.45, 0.5, 0.55, 1.0]
    };
    spec.world_body_mut()
        .add_geom()
        .with_name(name)
        .with_type(MjtGeomBase::mjGEOM_BOX)
        .with_size(half)
        .with_pos(pos)
        .with_contype(1)
        .with_conaffinity(0)
        .with_condim(3)
        .with_friction([friction, 0.005, 0.0001])
        .with_rgba(rgba);
}

/// A static box besides the table (a shelf, a platform to place objects on). Like the table it
/// has collision bit 1, so hand links and objects touch it and a guarded move stops on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    /// Geom name; must differ from the table's and every other surface's.
    pub name: String,
    /// Full extents along x, y, z (m).
    pub size: [f64; 3],
    /// Centre of the box (m).
    pub pos: [f64; 3],
    /// Sliding friction of its top.
    pub friction: f64,
}

impl Surface {
    /// Height of the box's top face (m).
    pub fn top(&self) -> f64 {
        self.pos[2] + self.size[2] / 2.0
    }

    /// Checks sizes, position and friction; the error says which.
    pub fn validate(&self) -> Result<(), String> {
        if self.name.is_empty() || self.name == TABLE_GEOM || self.name.contains('\0') {
            return Err(format!(
                "surface name {:?} is empty, the table's or holds a NUL character",
                self.name
            ));
        }
        if self.size.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(format!(
                "surface {}: size {:?} is not positive",
                self.name, self.size
            ));
        }
        if self.pos.iter().any(|v| !v.is_finite()) {
            return Err(format!("surface {}: position is not finite", self.name));
        }
        if !(self.friction.is_finite() && self.friction > 0.0 && self.friction <= 3.0) {
            return Err(format!(
                "surface {}: friction {} is not a physical coefficient",
                self.name, self.friction
            ));
        }
        Ok(())
    }
}

/// The spec of a scene: the hand, a table whose top is at z = 0, the static `surfaces`, and
/// optionally one object. Each motor's control range is set to its described stall torque (over
/// the actuator's gear), so the description, not the MJCF, says what the motors can do; a motor
/// that is not a torque motor is refused, since Tactus closes the servos itself.
pub fn scene_spec(
    hand: &HandModel,
    object: Option<&ObjectSpec>,
    options: &WorldOptions,
    surfaces: &[Surface],
) -> Result<MjSpec, SimError> {
    let model_error = |reason: String| SimError::Model {
        hand: hand.name.clone(),
        object: object.map_or("no object".into(), |o| o.name.clone()),
        reason,
    };
    let mut spec = MjSpec::from_xml(&hand.mjcf)
        .map_err(|e| model_error(format!("{}: {e}", hand.mjcf.display())))?;
    spec.set_modelname(&format!("tactus_{}", hand.name));
    for (i, m) in hand.motors.iter().enumerate() {
        let bad = |reason: String| SimError::HandFile {
            path: hand.description.clone(),
            key: format!("motors[{i}].name"),
            reason,
        };
        let a = spec.actuator_mut(&m.name).ok_or_else(|| {
            bad(format!(
                "the MJCF ({}) has no actuator named {:?}",
                hand.mjcf.display(),
                m.name
            ))
        })?;
        if a.biastype() != MjtBias::mjBIAS_NONE || a.dyntype() != MjtDyn::mjDYN_NONE {
            return Err(bad(format!(
                "actuator {:?} is not a torque motor (<motor>): Tactus closes the position and \
                 velocity servos itself, with the gains of [servos]",
                m.name
            )));
        }
        let gear = a.gear()[0];
        if !(gear.is_finite() && gear > 0.0) {
            return Err(bad(format!("actuator {:?} has gear {gear}", m.name)));
        }
        a.set_ctrllimited(MjtLimited::mjLIMITED_TRUE);
        *a.ctrlrange_mut() = [-m.torque_limit / gear, m.torque_limit / gear];
    }
    let opt = spec.option_mut();
    opt.timestep = options.timestep;
    opt.cone = options.cone.mujoco() as i32;
    opt.impratio = options.impratio;
    opt.integrator = MjtIntegrator::mjINT_IMPLICITFAST as i32;
    let visual = spec.visual_mut();
    visual.global.offwidth = 1280;
    visual.global.offheight = 960;
    spec.world_body_mut()
        .add_light()
        .with_pos([0.0, 0.0, 1.5])
        .with_dir([0.0, 0.0, -1.0]);
    add_static_box(
        &mut spec,
        TABLE_GEOM,
        [0.6, 0.6, 0.02],
        [0.0, 0.0, -0.02],
        options.table_friction,
    );
    for sf in surfaces {
        let half = sf.size.map(|v| v / 2.0);
        add_static_box(&mut spec, &sf.name, half, sf.pos, sf.friction);
    }
    if let Some(o) = object {
        add_object(&mut spec, o);
    }
    Ok(spec)
}
