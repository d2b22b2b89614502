//! Views and the orthographic camera that frames one or more meshes.

use crate::{Error, Result, TriMesh, Vec3};
use std::str::FromStr;

/// A viewing direction: where the camera sits, seen from the centre of the meshes.
///
/// Meshes are taken as y-up (the OBJ and glTF convention). `front` looks from +z, `back`
/// from −z, `right` from +x, `left` from −x, `top` from +y (with −z up in the picture), and
/// `iso` is azimuth 45°, elevation 30°. An azimuth turns about +y from +z towards +x; an
/// elevation lifts the camera above the xz-plane (both in degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Degrees about +y, from +z towards +x.
    pub azimuth_deg: f64,
    /// Degrees above the xz-plane, in [−90, 90].
    pub elevation_deg: f64,
}

impl View {
    /// The view from azimuth and elevation in degrees.
    pub fn new(azimuth_deg: f64, elevation_deg: f64) -> Self {
        View {
            azimuth_deg,
            elevation_deg,
        }
    }

    /// The isometric-like default: azimuth 45°, elevation 30°.
    pub fn iso() -> Self {
        View::new(45.0, 30.0)
    }

    /// Unit vector from the target towards the camera.
    pub fn direction(&self) -> Vec3 {
        let (az, el) = (
            self.azimuth_deg.to_radians(),
            self.elevation_deg.to_radians(),
        );
        Vec3::new(az.sin() * el.cos(), el.sin(), az.cos() * el.cos())
    }
}

impl Default for View {
    fn default() -> Self {
        View::iso()
    }
}

impl FromStr for View {
    type Err = Error;

    /// `front`, `back`, `left`, `right`, `top`, `iso`, or `AZ,EL` in degrees.
    fn from_str(s: &str) -> Result<Self> {
        let named = match s.trim().to_ascii_lowercase().as_str() {
            "front" => Some(View::new(0.0, 0.0)),
            "back" => Some(View::new(180.0, 0.0)),
            "right" => Some(View::new(90.0, 0.0)),
            "left" => Some(View::new(-90.0, 0.0)),
            "top" => Some(View::new(0.0, 90.0)),
            "iso" => Some(View::iso()),
            _ => None,
        };
        if let Some(v) = named {
            return Ok(v);
        }
        let bad = || {
            Error::BadInput(format!(
                "view {s:?}: expected front, back, left, right, top, iso or AZ,EL in degrees \
                 (elevation within ±90)"
            ))
        };
        let (az, el) = s.split_once(',').ok_or_else(bad)?;
        let az: f64 = az.trim().parse().map_err(|_| bad())?;
        let el: f64 = el.trim().parse().map_err(|_| bad())?;
        if !(az.is_finite() && el.is_finite() && el.abs() <= 90.0) {
            return Err(bad());
        }
        Ok(View::new(az, el))
    }
}

/// An orthographic camera: an orthonormal frame and the sphere it frames.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Centre of the framed sphere (the target).
    pub centre: Vec3,
    /// Radius of the framed sphere.
    pub radius: f64,
    /// Picture right, in world coordinates.
    pub right: Vec3,
    /// Picture up, in world coordinates.
    pub up: Vec3,
    /// From the target towards the camera (depth grows towards the viewer).
    pub towards_viewer: Vec3,
}

impl Camera {
    /// A camera looking along `view` at the bounding box of every referenced, finite vertex
    /// of `meshes`, framing the smallest sphere about the box's centre that holds them all.
    /// Fails when no mesh has a face with finite vertices.
    pub fn framing(meshes: &[&TriMesh], view: View) -> Result<Camera> {
        let points = || {
            meshes.iter().flat_map(|m| {
                m.faces
                    .iter()
                    .flatten()
                    .map(|&v| m.positions[v])
                    .filter(|p| p.iter().all(|c| c.is_finite()))
            })
        };
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for p in points() {
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        if lo.x.is_infinite() {
            return Err(Error::BadInput(
                "nothing to render: no face with finite vertices".into(),
            ));
        }
        let centre = 0.5 * (lo + hi);
        let radius = points().map(|p| (p - centre).norm()).fold(0.0, f64::max);
        let d = view.direction();
        // Straight down or up: the picture's up is −z (front at the bottom) or +z.
        let hint = if d.y.abs() > 1.0 - 1e-9 {
            Vec3::new(0.0, 0.0, -d.y.signum())
        } else {
            Vec3::y()
        };
        let right = hint.cross(&d).normalize();
        let up = d.cross(&right);
        Ok(Camera {
            centre,
            radius: if radius > 0.0 { radius } else { 1.0 },
            right,
            up,
            towards_viewer: d,
        })
    }

    /// `p` in camera coordinates: (right, up, depth towards the viewer), relative to the
    /// centre.
    pub fn to_camera(&self, p: &Vec3) -> Vec3 {
        let q = p - self.centre;
        Vec3::new(
            q.dot(&self.right),
            q.dot(&self.up),
            q.dot(&self.towards_viewer),
        )
    }
}
