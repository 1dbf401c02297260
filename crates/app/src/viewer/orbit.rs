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

    /// An orbit that starts at `c`'s view but pivots about the point of its
    /// view line nearest `centre` (the scene's), not about `c.target`: a
    /// glTF camera's target is just one unit in front of it.
    pub fn about(c: &Camera, centre: Vec3) -> Self {
        let eye = Vec3::from(c.eye);
        let forward = (Vec3::from(c.target) - eye).normalize_or(Vec3::NEG_Z);
        let along = (centre - eye).dot(forward);
        let distance = if along > 1e-6 {
            along
        } else {
            (centre - eye).length().max(1e-3)
        };
        Orbit::from_camera(&Camera {
            target: (eye + forward * distance).to_array(),
            ..*c
        })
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
