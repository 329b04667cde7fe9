//! The orthographic camera of a render: a view direction, and the scale and centre that fit the
//! scene's bounding box into the image with a margin.

use crate::types::{Point3, Vector3};

/// Where the camera looks from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum View {
    /// From (+1, −1, +1), z up: the default, three faces of the box visible.
    Iso,
    /// From −y, z up.
    Front,
    /// From +y, z up.
    Back,
    /// From +z, y up.
    Top,
    /// From −z, y up.
    Bottom,
    /// From −x, z up.
    Left,
    /// From +x, z up.
    Right,
}

impl View {
    /// Every view with its name.
    pub const NAMES: &'static [(&'static str, View)] = &[
        ("iso", View::Iso),
        ("front", View::Front),
        ("back", View::Back),
        ("top", View::Top),
        ("bottom", View::Bottom),
        ("left", View::Left),
        ("right", View::Right),
    ];

    /// The view of a name in [`View::NAMES`].
    pub fn from_name(name: &str) -> Option<View> {
        View::NAMES.iter().find(|(n, _)| *n == name).map(|&(_, v)| v)
    }

    /// The names of [`View::NAMES`], comma-separated (for messages).
    pub fn names() -> String {
        View::NAMES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
    }

    /// The direction the camera looks along and the up direction.
    fn axes(self) -> (Vector3, Vector3) {
        match self {
            View::Iso => (Vector3::new(-1.0, 1.0, -1.0).normalize(), Vector3::Z),
            View::Front => (Vector3::Y, Vector3::Z),
            View::Back => (-Vector3::Y, Vector3::Z),
            View::Top => (-Vector3::Z, Vector3::Y),
            View::Bottom => (Vector3::Z, Vector3::Y),
            View::Left => (Vector3::X, Vector3::Z),
            View::Right => (-Vector3::X, Vector3::Z),
        }
    }
}

/// A point in the image: pixel coordinates (x right, y down) and depth (larger is farther).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projected {
    /// Pixel column (continuous).
    pub x: f64,
    /// Pixel row (continuous, downwards).
    pub y: f64,
    /// Distance along the view direction.
    pub depth: f64,
}

/// An orthographic camera fitted to a set of points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The view direction (unit).
    pub forward: Vector3,
    /// Image right (unit).
    pub right: Vector3,
    /// Image up (unit).
    pub up: Vector3,
    centre: Point3,
    scale: f64,
    width: f64,
    height: f64,
}

impl Camera {
    /// The camera of `view` that fits `points` into a `width × height` image with a margin of 5%
    /// on each side. Degenerate extents (one point, a line seen end-on) get a unit scale around
    /// the points.
    pub fn fit(view: View, points: &[Point3], width: u32, height: u32) -> Camera {
        let (forward, up0) = view.axes();
        let right = forward.cross(up0).normalize();
        let up = right.cross(forward);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            let s = [p.dot(right), p.dot(up)];
            for a in 0..2 {
                lo[a] = lo[a].min(s[a]);
                hi[a] = hi[a].max(s[a]);
            }
        }
        if points.is_empty() {
            (lo, hi) = ([-1.0; 2], [1.0; 2]);
        }
        let (w, h) = (f64::from(width), f64::from(height));
        let extent = [(hi[0] - lo[0]).max(0.0), (hi[1] - lo[1]).max(0.0)];
        let fit = |e: f64, px: f64| if e > 0.0 { 0.9 * px / e } else { f64::INFINITY };
        let mut scale = fit(extent[0], w).min(fit(extent[1], h));
        if !scale.is_finite() {
            scale = 0.45 * w.min(h);
        }
        let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        let centre = right * mid[0] + up * mid[1];
        Camera { forward, right, up, centre, scale, width: w, height: h }
    }

    /// The image position and depth of `p`.
    pub fn project(&self, p: Point3) -> Projected {
        let d = p - self.centre;
        Projected {
            x: self.width / 2.0 + d.dot(self.right) * self.scale,
            y: self.height / 2.0 - d.dot(self.up) * self.scale,
            depth: d.dot(self.forward),
        }
    }

    /// Pixels per unit length.
    pub fn scale(&self) -> f64 {
        self.scale
    }
}
