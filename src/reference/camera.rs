//! The camera of docs/conventions.md#camera-and-view-space: `look_at(eye, target, up)` as
//! gluLookAt, a perspective (gluPerspective) or orthographic projection, and the NDC-to-raster map
//! with y down.
//!
//! Conventions, exactly as docs/conventions.md#camera-and-view-space fixes them:
//! - view space: right-handed, the camera looks down -Z, +Y up; view depth d = -z_view;
//! - `fov_y_deg` is the full vertical angle, aspect = width / height;
//! - homogeneous clip coordinates: X = x_view / half_w, Y = y_view / half_h and W = d
//!   (perspective) or W = 1 (orthographic), NDC = (X / W, Y / W);
//! - raster: xr = (xn + 1) / 2 * width, yr = (1 - yn) / 2 * height (y down, row 0 at the top);
//!   pixel (x, y) covers [x, x+1) x [y, y+1).
//!
//! The inverse map, [`ViewCamera::ray`], gives the world ray through a raster point; the renderer
//! shades a sample at the intersection of that ray with the sample's surface.

use crate::scene::{Camera, Projection};
use glam::{DVec2, DVec3};

/// A scene camera with its view basis and projection constants precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewCamera {
    pub eye: DVec3,
    /// View +X in world space: normalize(forward x up).
    pub right: DVec3,
    /// View +Y in world space: right x forward.
    pub up: DVec3,
    /// The viewing direction, view -Z in world space: normalize(target - eye).
    pub forward: DVec3,
    pub width: u32,
    pub height: u32,
    /// Half the view volume's width and height: at unit depth for a perspective camera
    /// (tan(fov_y / 2) * aspect and tan(fov_y / 2)), in world units for an orthographic one.
    pub half_w: f64,
    pub half_h: f64,
    pub perspective: bool,
    pub near: f64,
    pub far: f64,
}

impl ViewCamera {
    /// gluLookAt's basis: f = normalize(target - eye), s = normalize(f x up), u = s x f.
    /// The scene loader has already refused a zero view direction and an up parallel to it.
    pub fn new(c: &Camera) -> Self {
        let forward = (c.target - c.eye).normalize();
        let right = forward.cross(c.up).normalize();
        let up = right.cross(forward);
        let aspect = c.width as f64 / c.height as f64;
        let (half_h, perspective) = match c.projection {
            Projection::Perspective { fov_y_deg } => ((fov_y_deg.to_radians() / 2.0).tan(), true),
            Projection::Orthographic { height } => (height / 2.0, false),
        };
        ViewCamera {
            eye: c.eye,
            right,
            up,
            forward,
            width: c.width,
            height: c.height,
            half_w: half_h * aspect,
            half_h,
            perspective,
            near: c.near,
            far: c.far,
        }
    }

    /// World to view space: (x, y, z) with the camera looking down -z.
    #[inline]
    pub fn to_view(&self, p: DVec3) -> DVec3 {
        let d = p - self.eye;
        DVec3::new(d.dot(self.right), d.dot(self.up), -d.dot(self.forward))
    }

    /// Homogeneous clip coordinates (X, Y, W) of a view-space point (see the module docs).
    #[inline]
    pub fn clip_coords(&self, v: DVec3) -> DVec3 {
        let w = if self.perspective { -v.z } else { 1.0 };
        DVec3::new(v.x / self.half_w, v.y / self.half_h, w)
    }

    /// Raster position of a view-space point; only meaningful for W > 0 (after near clipping).
    #[inline]
    pub fn to_raster(&self, v: DVec3) -> DVec2 {
        let c = self.clip_coords(v);
        self.ndc_to_raster(DVec2::new(c.x / c.z, c.y / c.z))
    }

    /// xr = (xn + 1) / 2 * width, yr = (1 - yn) / 2 * height.
    #[inline]
    pub fn ndc_to_raster(&self, n: DVec2) -> DVec2 {
        DVec2::new(
            (n.x + 1.0) / 2.0 * self.width as f64,
            (1.0 - n.y) / 2.0 * self.height as f64,
        )
    }

    /// The inverse of [`Self::ndc_to_raster`].
    #[inline]
    pub fn raster_to_ndc(&self, r: DVec2) -> DVec2 {
        DVec2::new(
            2.0 * r.x / self.width as f64 - 1.0,
            1.0 - 2.0 * r.y / self.height as f64,
        )
    }

    /// The world ray (origin, direction) through raster point `r`. The direction's component
    /// along `forward` is exactly the unit of view depth: a point `origin + t * dir` has view
    /// depth `t` (perspective: origin = eye, dir = forward + xn half_w right + yn half_h up;
    /// orthographic: origin on the eye's plane, dir = forward).
    #[inline]
    pub fn ray(&self, r: DVec2) -> (DVec3, DVec3) {
        let n = self.raster_to_ndc(r);
        let lateral = self.right * (n.x * self.half_w) + self.up * (n.y * self.half_h);
        if self.perspective {
            (self.eye, self.forward + lateral)
        } else {
            (self.eye + lateral, self.forward)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(projection: Projection) -> ViewCamera {
        ViewCamera::new(&Camera {
            eye: DVec3::new(0.0, 0.0, 5.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            projection,
            width: 200,
            height: 100,
            near: 0.1,
            far: 100.0,
        })
    }

    #[test]
    fn looks_down_minus_z_with_y_up_and_raster_y_down() {
        let c = camera(Projection::Perspective { fov_y_deg: 90.0 });
        assert_eq!(c.forward, DVec3::NEG_Z);
        assert_eq!(c.right, DVec3::X);
        assert_eq!(c.up, DVec3::Y);
        // The target projects to the image centre.
        assert_eq!(c.to_raster(c.to_view(DVec3::ZERO)), DVec2::new(100.0, 50.0));
        // fov 90: tan 45 = 1, so at depth 5 the top edge of the view is y = 5 -> raster row 0,
        // and the right edge x = 5 * aspect = 10 -> raster column 200.
        let top = c.to_raster(c.to_view(DVec3::new(0.0, 5.0, 0.0)));
        let right = c.to_raster(c.to_view(DVec3::new(10.0, 0.0, 0.0)));
        assert!((top - DVec2::new(100.0, 0.0)).length() < 1e-12, "{top}");
        assert!(
            (right - DVec2::new(200.0, 50.0)).length() < 1e-12,
            "{right}"
        );
    }

    #[test]
    fn orthographic_maps_the_view_volume_to_the_image() {
        let c = camera(Projection::Orthographic { height: 4.0 });
        // half_h = 2, half_w = 4: (x, y) = (-4, 2) is the top-left corner, whatever the depth.
        let tl = c.to_raster(c.to_view(DVec3::new(-4.0, 2.0, -30.0)));
        assert_eq!(tl, DVec2::ZERO);
    }

    #[test]
    fn rays_pass_through_the_points_that_project_to_them() {
        for c in [
            camera(Projection::Perspective { fov_y_deg: 50.0 }),
            camera(Projection::Orthographic { height: 3.0 }),
        ] {
            let r = DVec2::new(37.5, 81.25);
            let (o, d) = c.ray(r);
            let p = o + d * 7.0;
            let back = c.to_raster(c.to_view(p));
            assert!((back - r).length() < 1e-9, "{back} vs {r}");
            // View depth of o + t d is t.
            assert!((-c.to_view(p).z - 7.0).abs() < 1e-12);
        }
    }
}
