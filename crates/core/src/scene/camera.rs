//! Cameras: the perspective camera a render uses, and the one rule that
//! chooses it (docs/design.md): explicit eye and target, else the scene's
//! camera, else an automatic framing of the scene's bounds.

use glam::{Mat4, Vec3};

use super::Scene;

/// A perspective camera: where it is and where it looks.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Camera {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    pub yfov_deg: f32,
}

impl Camera {
    /// An orthonormal (right, up, forward) basis; the camera looks along forward.
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let eye = Vec3::from(self.eye);
        let forward = (Vec3::from(self.target) - eye).normalize();
        let mut up = Vec3::from(self.up);
        if up.cross(forward).length_squared() < 1e-12 {
            up = if forward.y.abs() < 0.9 {
                Vec3::Y
            } else {
                Vec3::Z
            };
        }
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        (right, up, forward)
    }

    /// tan(yfov / 2): half the image plane's height at distance 1.
    pub fn tan_half_fov(&self) -> f32 {
        (0.5 * self.yfov_deg.to_radians()).tan()
    }

    /// The image plane of a `width x height` image: (right, up, forward),
    /// right and up scaled by the half-extents of the plane at distance 1,
    /// so that the camera ray at normalized device coordinates (x, y) in
    /// [-1, 1]^2 (y up) is `forward + x right + y up`. The GPU's camera
    /// rays are made from these (frame.wgsl's `camera_ray`).
    pub fn image_plane(&self, width: u32, height: u32) -> (Vec3, Vec3, Vec3) {
        let (right, up, forward) = self.basis();
        let tan_half = self.tan_half_fov();
        let aspect = width as f32 / height as f32;
        (right * tan_half * aspect, up * tan_half, forward)
    }

    /// The unit direction of the camera ray through raster position
    /// `(x, y)` of a `size` image (pixels, y = 0 at the top: pixel (i, j)
    /// spans [i, i + 1) x [j, j + 1)), as the GPU traces it. The one camera
    /// ray of the CPU twins and the tests.
    pub fn ray_direction(&self, size: (u32, u32), (x, y): (f32, f32)) -> Vec3 {
        let (right, up, forward) = self.image_plane(size.0, size.1);
        let ndc_x = 2.0 * x / size.0 as f32 - 1.0;
        let ndc_y = 1.0 - 2.0 * y / size.1 as f32;
        (forward + ndc_x * right + ndc_y * up).normalize()
    }

    /// A camera from a world-from-camera matrix (which may include scale):
    /// the camera sits at the origin of its frame and looks down its -Z.
    pub fn from_world_from_camera(world_from_camera: Mat4, yfov_deg: f32) -> Self {
        let eye = world_from_camera.transform_point3(Vec3::ZERO);
        let forward = world_from_camera.transform_vector3(Vec3::NEG_Z).normalize();
        let up = world_from_camera.transform_vector3(Vec3::Y).normalize();
        Camera {
            eye: eye.to_array(),
            target: (eye + forward).to_array(),
            up: up.to_array(),
            yfov_deg,
        }
    }

    /// The default vertical field of view of an automatic framing.
    pub const DEFAULT_YFOV_DEG: f32 = 40.0;

    /// A camera that frames a bounding box from the front (+Z), a little
    /// to the right and above, so that the whole box is in view with a
    /// vertical field of view of `yfov_deg`.
    pub fn framing(min: Vec3, max: Vec3, aspect: f32, yfov_deg: f32) -> Self {
        let centre = 0.5 * (min + max);
        let radius = (0.5 * (max - min).length()).max(1e-6);
        // The narrower of the two fields of view must hold the bounding sphere.
        let half_y = (0.5 * yfov_deg).to_radians();
        let half_x = (half_y.tan() * aspect).atan();
        let half = half_y.min(half_x);
        let distance = radius / half.sin() * 1.05;
        let direction = Vec3::new(0.35, 0.35, 1.0).normalize();
        let eye = centre + direction * distance;
        Camera {
            eye: eye.to_array(),
            target: centre.to_array(),
            up: [0.0, 1.0, 0.0],
            yfov_deg,
        }
    }
}

/// The camera a user asked for (the command line's `--eye/--target/--up`,
/// `--camera` and `--yfov`), resolved against a scene by [`Scene::camera`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraRequest {
    /// An explicit eye and target: used whatever the scene has.
    pub look: Option<(Vec3, Vec3)>,
    /// Up vector of an explicit camera.
    pub up: Vec3,
    /// Which of the scene's cameras (glTF node order); the first when `None`.
    pub index: Option<usize>,
    /// Vertical field of view of an explicit or automatic camera, degrees.
    pub yfov_deg: f32,
}

impl CameraRequest {
    /// What can be checked without the scene: the field of view, and an
    /// explicit eye apart from its target.
    pub fn check(&self) -> Result<(), CameraError> {
        if !(self.yfov_deg > 0.0 && self.yfov_deg < 180.0) {
            return Err(CameraError::BadFieldOfView(self.yfov_deg));
        }
        match self.look {
            Some((eye, target)) if (target - eye).length_squared() == 0.0 => {
                Err(CameraError::SameEyeAndTarget)
            }
            _ => Ok(()),
        }
    }
}

impl Default for CameraRequest {
    fn default() -> Self {
        CameraRequest {
            look: None,
            up: Vec3::Y,
            index: None,
            yfov_deg: Camera::DEFAULT_YFOV_DEG,
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CameraError {
    #[error("--eye and --target are the same point")]
    SameEyeAndTarget,
    #[error("--yfov must be between 0 and 180 degrees, got {0}")]
    BadFieldOfView(f32),
    #[error(
        "{scene}: camera {index} does not exist (the scene has {})",
        crate::color::count(*count, "perspective camera", "perspective cameras")
    )]
    NoSuchCamera {
        scene: String,
        index: usize,
        count: usize,
    },
}

impl Scene {
    /// The camera docs/design.md prescribes: explicit eye and target, else the
    /// scene's camera (`request.index`, or its first), else an automatic
    /// framing of the bounds for an image of the given aspect ratio.
    pub fn camera(&self, request: &CameraRequest, aspect: f32) -> Result<Camera, CameraError> {
        request.check()?;
        let yfov_deg = request.yfov_deg;
        if let Some((eye, target)) = request.look {
            return Ok(Camera {
                eye: eye.to_array(),
                target: target.to_array(),
                up: request.up.to_array(),
                yfov_deg,
            });
        }
        if let Some(index) = request.index {
            return self
                .cameras
                .get(index)
                .copied()
                .ok_or_else(|| CameraError::NoSuchCamera {
                    scene: self.name.clone(),
                    index,
                    count: self.cameras.len(),
                });
        }
        if let Some(c) = self.cameras.first() {
            return Ok(*c);
        }
        let (min, max) = self.bounds();
        Ok(Camera::framing(min, max, aspect, yfov_deg))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_under_a_scaled_parent_keeps_its_view() {
        let world =
            Mat4::from_scale(Vec3::splat(3.0)) * Mat4::from_translation(Vec3::new(0.0, 1.0, 2.0));
        let c = Camera::from_world_from_camera(world, 45.0);
        assert_eq!(c.eye, [0.0, 3.0, 6.0]);
        let (_, up, forward) = c.basis();
        assert!((forward - Vec3::NEG_Z).length() < 1e-6);
        assert!((up - Vec3::Y).length() < 1e-6);
    }
}
