//! The pinhole depth camera: a [`Pose`] (camera to world), [`Intrinsics`] (OpenCV's
//! convention: pixel `(u, v)` looks along `((u - cx) / fx, (v - cy) / fy, 1)` in the
//! optical frame, x right, y down, z forward) and the depth image as measured points.
//!
//! A pixel's value is its depth along the optical axis, metres. Zero, a negative value or
//! NaN is no measurement (skipped); a depth at or beyond `max_range`, or infinity, is a
//! ray with no return, which clears the cells it passes up to `max_range`.
//!
//! ```
//! use skyroute_core::session::depth::{Intrinsics, Pose};
//! let pose = Pose::looking_along([0.0, 0.0, 5.0], [1.0, 0.0, 0.0]).unwrap();
//! let k = Intrinsics::from_fov(160, 120, 90.0, 60.0).unwrap();
//! // The central pixel at depth 10 m: 10 m ahead of the camera.
//! let p = pose.pixel_point(&k, 80.0, 60.0, 10.0);
//! assert!((p[0] - 10.0).abs() < 1e-9 && p[1].abs() < 1e-9 && (p[2] - 5.0).abs() < 1e-9);
//! ```

use crate::error::{Error, Result};
use crate::geom::{norm, P3};

/// Where the camera is and how it is turned: `rotation` maps the optical frame to the
/// world (its columns are the camera's x, y, z axes in the world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The camera's position in the world, metres.
    pub position: P3,
    /// Optical frame to world, row-major.
    pub rotation: [[f64; 3]; 3],
}

impl Pose {
    /// A camera at `position` whose optical axis points along `forward`, level (its x
    /// axis horizontal, y pointing down as far as `forward` allows). `None` when
    /// `forward` is zero or not finite.
    pub fn looking_along(position: P3, forward: P3) -> Option<Pose> {
        let n = norm(forward);
        if !(n.is_finite() && n > 0.0) {
            return None;
        }
        let z = [forward[0] / n, forward[1] / n, forward[2] / n];
        // x = z cross up (right of the view), up = world z, or world y when looking straight up or down.
        let up = if z[2].abs() > 0.999 { [0.0, 1.0, 0.0] } else { [0.0, 0.0, 1.0] };
        let x = cross(z, up);
        let xn = norm(x);
        let x = [x[0] / xn, x[1] / xn, x[2] / xn];
        let y = cross(z, x);
        Some(Pose { position, rotation: [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]] })
    }

    /// The pose from a 4 x 4 camera-to-world matrix, row-major. Errors name `pose`: a
    /// value that is not finite, a last row other than `0 0 0 1`, a rotation that is not
    /// orthonormal (within 1e-3).
    pub fn from_matrix(m: &[[f64; 4]; 4]) -> Result<Pose> {
        if m.iter().flatten().any(|x| !x.is_finite()) {
            return Err(Error::invalid("pose", m, "must be finite"));
        }
        if m[3] != [0.0, 0.0, 0.0, 1.0] {
            return Err(Error::invalid("pose", m[3], "the last row must be [0, 0, 0, 1]"));
        }
        let r = [[m[0][0], m[0][1], m[0][2]], [m[1][0], m[1][1], m[1][2]], [m[2][0], m[2][1], m[2][2]]];
        for i in 0..3 {
            for j in 0..3 {
                let d: f64 = (0..3).map(|k| r[k][i] * r[k][j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                if (d - want).abs() > 1e-3 {
                    return Err(Error::invalid("pose", r, "the rotation block must be orthonormal"));
                }
            }
        }
        Ok(Pose { position: [m[0][3], m[1][3], m[2][3]], rotation: r })
    }

    /// The 4 x 4 camera-to-world matrix, row-major.
    pub fn matrix(&self) -> [[f64; 4]; 4] {
        let r = &self.rotation;
        let t = self.position;
        [
            [r[0][0], r[0][1], r[0][2], t[0]],
            [r[1][0], r[1][1], r[1][2], t[1]],
            [r[2][0], r[2][1], r[2][2], t[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }

    /// The world direction (not unit) of pixel `(u, v)`: the optical-frame ray
    /// `((u - cx) / fx, (v - cy) / fy, 1)` turned into the world.
    #[inline]
    pub fn pixel_direction(&self, k: &Intrinsics, u: f64, v: f64) -> P3 {
        let c = [(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0];
        let r = &self.rotation;
        [
            r[0][0] * c[0] + r[0][1] * c[1] + r[0][2] * c[2],
            r[1][0] * c[0] + r[1][1] * c[1] + r[1][2] * c[2],
            r[2][0] * c[0] + r[2][1] * c[1] + r[2][2] * c[2],
        ]
    }

    /// The world point of pixel `(u, v)` at `depth` along the optical axis.
    #[inline]
    pub fn pixel_point(&self, k: &Intrinsics, u: f64, v: f64, depth: f64) -> P3 {
        let d = self.pixel_direction(k, u, v);
        [self.position[0] + d[0] * depth, self.position[1] + d[1] * depth, self.position[2] + d[2] * depth]
    }
}

fn cross(a: P3, b: P3) -> P3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Pinhole intrinsics, pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length in x.
    pub fx: f64,
    /// Focal length in y.
    pub fy: f64,
    /// Principal point, x.
    pub cx: f64,
    /// Principal point, y.
    pub cy: f64,
}

impl Intrinsics {
    /// Checked intrinsics: `fx`, `fy` finite and > 0, `cx`, `cy` finite (each error names
    /// its argument).
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Result<Self> {
        for (name, v) in [("fx", fx), ("fy", fy)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(name, v, "must be a positive number of pixels"));
            }
        }
        for (name, v) in [("cx", cx), ("cy", cy)] {
            if !v.is_finite() {
                return Err(Error::invalid(name, v, "must be finite"));
            }
        }
        Ok(Intrinsics { fx, fy, cx, cy })
    }

    /// The intrinsics of a `width` x `height` image spanning `hfov_deg` x `vfov_deg`,
    /// principal point at the centre. Errors name `fov` (each angle in (0, 180)) or
    /// `width` / `height` (at least 1).
    pub fn from_fov(width: usize, height: usize, hfov_deg: f64, vfov_deg: f64) -> Result<Self> {
        for (name, v) in [("width", width), ("height", height)] {
            if v == 0 {
                return Err(Error::invalid(name, v, "must be at least 1 pixel"));
            }
        }
        for v in [hfov_deg, vfov_deg] {
            if !(v.is_finite() && v > 0.0 && v < 180.0) {
                return Err(Error::invalid("fov", v, "each angle must be in (0, 180) degrees"));
            }
        }
        let fx = width as f64 / 2.0 / (hfov_deg.to_radians() / 2.0).tan();
        let fy = height as f64 / 2.0 / (vfov_deg.to_radians() / 2.0).tan();
        Intrinsics::new(fx, fy, width as f64 / 2.0, height as f64 / 2.0)
    }
}

/// The scan of a depth image: per pixel with a measurement, `(point, true)` for a return
/// or `(point at max_range, false)` for a ray with none, appended to `out`.
pub fn depth_scan(depth: &[f32], width: usize, pose: &Pose, k: &Intrinsics, max_range: f64, out: &mut Vec<(P3, bool)>) {
    for (i, &d) in depth.iter().enumerate() {
        let d = d as f64;
        if d.is_nan() || d <= 0.0 {
            continue;
        }
        let (u, v) = ((i % width) as f64, (i / width) as f64);
        let dir = pose.pixel_direction(k, u, v);
        let len = norm(dir);
        if d.is_infinite() || d * len >= max_range {
            let s = max_range / len;
            out.push((
                [pose.position[0] + dir[0] * s, pose.position[1] + dir[1] * s, pose.position[2] + dir[2] * s],
                false,
            ));
        } else {
            out.push((
                [pose.position[0] + dir[0] * d, pose.position[1] + dir[1] * d, pose.position[2] + dir[2] * d],
                true,
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_round_trips_through_its_matrix_and_bad_matrices_are_errors() {
        let p = Pose::looking_along([1.0, 2.0, 3.0], [1.0, 1.0, 0.2]).unwrap();
        assert_eq!(Pose::from_matrix(&p.matrix()).unwrap(), p);
        let mut m = p.matrix();
        m[0][0] = 2.0;
        assert_eq!(Pose::from_matrix(&m).unwrap_err().field(), "pose");
        m[0][0] = f64::NAN;
        assert_eq!(Pose::from_matrix(&m).unwrap_err().field(), "pose");
        assert!(Pose::looking_along([0.0; 3], [0.0; 3]).is_none());
        // Straight down is a valid view too.
        assert!(Pose::looking_along([0.0; 3], [0.0, 0.0, -1.0]).is_some());
    }

    #[test]
    fn intrinsics_must_be_positive() {
        assert_eq!(Intrinsics::new(0.0, 1.0, 0.0, 0.0).unwrap_err().field(), "fx");
        assert_eq!(Intrinsics::new(1.0, -1.0, 0.0, 0.0).unwrap_err().field(), "fy");
        assert_eq!(Intrinsics::new(1.0, 1.0, f64::NAN, 0.0).unwrap_err().field(), "cx");
        assert_eq!(Intrinsics::from_fov(160, 120, 180.0, 60.0).unwrap_err().field(), "fov");
    }
}
