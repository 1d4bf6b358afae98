//! Pictures of the simulation for the report, drawn by MuJoCo's own offscreen renderer (an EGL
//! context; where there is no GPU, Mesa's software rasteriser). A picture is for a reader, never
//! for a controller.
//!
//! OpenGL contexts belong to a thread: a [`Camera`] renders on the thread that made it.
use std::path::Path;

use mujoco_rs::renderer::MjRenderer;
use mujoco_rs::wrappers::mj_visualization::MjvCamera;

use crate::error::SimError;
use crate::scene::Scene;
use crate::sim_hand::SimHand;

/// Where the camera looks from: a point of interest, and the distance (m), azimuth and elevation
/// (degrees, MuJoCo's free camera) to view it from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub lookat: [f64; 3],
    pub distance: f64,
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
}

impl View {
    /// A three-quarter view of `lookat` from `distance`, slightly above it.
    pub fn three_quarter(lookat: [f64; 3], distance: f64) -> Self {
        Self {
            lookat,
            distance,
            azimuth_deg: 135.0,
            elevation_deg: -25.0,
        }
    }
}

/// An offscreen renderer for one scene's model.
pub struct Camera {
    renderer: MjRenderer,
}

fn render_err(e: impl std::fmt::Display) -> SimError {
    SimError::Render {
        reason: e.to_string(),
    }
}

impl Camera {
    /// A renderer of `width` x `height` pixels for `scene`'s model; an error (never a panic)
    /// when the machine has no OpenGL context to offer.
    pub fn new(scene: &Scene, width: usize, height: usize) -> Result<Self, SimError> {
        let renderer = MjRenderer::new(&scene.model, width, height, 0).map_err(render_err)?;
        Ok(Self { renderer })
    }

    /// Draws `sim` as it is now, seen from `view`, into the PNG file `path`.
    pub fn snapshot(&mut self, sim: &mut SimHand, view: View, path: &Path) -> Result<(), SimError> {
        let mut camera = MjvCamera::new_free(&sim.scene().model);
        camera.lookat = view.lookat;
        camera.distance = view.distance;
        camera.azimuth = view.azimuth_deg;
        camera.elevation = view.elevation_deg;
        self.renderer.set_camera(camera);
        self.renderer
            .sync_data(sim.data_mut())
            .map_err(render_err)?;
        self.renderer.render().map_err(render_err)?;
        self.renderer.save_rgb(path).map_err(|e| SimError::Render {
            reason: format!("{}: {e}", path.display()),
        })
    }
}
