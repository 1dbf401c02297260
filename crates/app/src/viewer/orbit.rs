//! The viewer's orbiting camera: a target, a distance and two angles.

use glam::Vec3;
use mediancut_core::scene::Camera;

/// An orbiting camera: a target, a distance and two angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    pub distance: f32,
    /// Rotation about +Y, radians (0 looks along -Z).
    pub yaw: f32,
    /// Elevation, radians.
    pub pitch: f32,
    pub yfov_deg: f32,
}

impl Orbit {
    pub fn from_camera(c: &Camera) -> Self {
        let eye = Vec3::from(c.eye);
        let target = Vec3::from(c.target);
        let offset = eye - target;
        let distance = offset.length().max(1e-6);
        let d = offset / distance;
        Orbit {
            target,
            distance,
            yaw: d.x.atan2(d.z),
            pitch: d.y.clamp(-1.0, 1.0).asin(),
            yfov_deg: c.yfov_deg,
        }
    }

    pub fn camera(&self) -> Camera {
        let d = Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        );
        Camera {
            eye: (self.target + d * self.distance).to_array(),
            target: self.target.to_array(),
            up: [0.0, 1.0, 0.0],
            yfov_deg: self.yfov_deg,
        }
    }
}
