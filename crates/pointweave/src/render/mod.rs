//! Headless software renders of clouds, meshes and curves as PNG images (`pointweave render`).
//!
//! * **Camera** ([`camera`]): orthographic, one of seven views ([`View`]), fitted to the scene's
//!   bounding box with a 5% margin. Orthographic, because the pictures are for judging shape and
//!   topology: sizes read the same everywhere in the image.
//! * **Meshes**: z-buffered triangles ([`raster`]), lit by a light from the viewer's upper left
//!   (`0.3 + 0.7 |n·l|`), flat (face normals) or smooth (area-weighted vertex normals,
//!   interpolated colours). Front faces (facing the camera) are blue-grey, back faces orange, so
//!   an inconsistent orientation or a hole shows at a glance. Boundary edges (one face) are drawn
//!   red and 2.5 px wide, non-manifold edges (three or more faces) magenta, on top of the surface;
//!   `wireframe` adds every edge in dark grey.
//! * **Clouds** (no triangles): round splats, shaded like faces by their normals when the file
//!   has them, otherwise by depth (nearer is brighter). The radius defaults from the point count
//!   and the projected area (`0.6 √(area / n)`, 0.75 to 6 px) so that a surface reads as closed.
//! * **Curves**: the file's edges and polylines in dark blue; an overlay (boundary loops from
//!   `pointweave boundary`, OBJ `l` lines or PLY edges with their own vertices) in a palette of
//!   six colours (amber first, distinct from the red of boundary edges), 3 px wide and in front
//!   of the surface within 15% of the depth range.
//!
//! The rasterizer is written here rather than taken from a crate: the 2D crates (tiny-skia and
//! the like) have no depth buffer, and a z-buffered triangle and line fill is a few dozen lines.
//! PNG encoding is the `png` crate's. The image is a function of the input alone (drawing
//! order fixed, ties to the first fragment drawn, no threads), so renders are byte-identical
//! across runs.

pub mod camera;
pub mod raster;

use std::path::Path;

pub use camera::{Camera, View};
pub use raster::{Canvas, Rgb};

use crate::io::{Dataset, IoError};
use crate::types::{Point3, Polyline, Vector3};

/// Flat or smooth shading of triangles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shading {
    /// One colour per face (its normal).
    #[default]
    Flat,
    /// Colours interpolated from area-weighted vertex normals.
    Smooth,
}

/// Options of [`render`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderParams {
    /// The view. Default [`View::Iso`].
    pub view: View,
    /// Image width in pixels (default 1024).
    pub width: u32,
    /// Image height in pixels (default 768).
    pub height: u32,
    /// Shading of triangles. Default flat.
    pub shading: Shading,
    /// Draw every triangle edge. Default `false`.
    pub wireframe: bool,
    /// Splat radius of cloud points in pixels; `None`: from the point count (module docs).
    pub point_radius: Option<f64>,
    /// Background colour. Default white.
    pub background: Rgb,
}

impl Default for RenderParams {
    fn default() -> Self {
        RenderParams {
            view: View::Iso,
            width: 1024,
            height: 768,
            shading: Shading::Flat,
            wireframe: false,
            point_radius: None,
            background: [255, 255, 255],
        }
    }
}

/// Curves drawn over the scene, with their own vertices (e.g. boundary loops read from a file).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overlay {
    /// The vertices the curves index.
    pub points: Vec<Point3>,
    /// Polylines (closed ones join their ends).
    pub polylines: Vec<Polyline>,
    /// Single edges.
    pub edges: Vec<[u32; 2]>,
}

/// Why a render failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// The image size is zero or too large.
    #[error("image size {width}x{height}: width and height must be 1 to 16384 pixels")]
    BadSize {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
    },
    /// A splat radius that is not a positive number of at most [`MAX_POINT_RADIUS`] pixels.
    #[error("point radius {radius} px: it must be more than 0 and at most {MAX_POINT_RADIUS} pixels")]
    BadPointRadius {
        /// The radius asked for.
        radius: f64,
    },
    /// Nothing to draw.
    #[error("nothing to draw: the input has no points")]
    NoPoints,
    /// A NaN or infinite coordinate.
    #[error("point {point} has a non-finite coordinate")]
    NonFinite {
        /// The point.
        point: usize,
    },
    /// An index past the end of its points.
    #[error("{what} {item} refers to point {index}, but there are {points}")]
    IndexOutOfRange {
        /// `triangle`, `edge`, `polyline` or `overlay`.
        what: &'static str,
        /// The item.
        item: usize,
        /// The index.
        index: u32,
        /// The number of points.
        points: usize,
    },
}

/// A rendered RGB image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGB bytes.
    pub rgb: Vec<u8>,
}

/// What [`render`] drew.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct RenderReport {
    /// Triangles drawn.
    pub triangles: usize,
    /// Points drawn as splats.
    pub points: usize,
    /// Line segments drawn (edges, polylines, wireframe, overlay).
    pub segments: usize,
    /// Boundary edges highlighted.
    pub boundary_edges: usize,
    /// Non-manifold edges highlighted.
    pub non_manifold_edges: usize,
    /// Splat radius used, pixels (0 without splats).
    pub point_radius: f64,
    /// Share of the pixels drawn on.
    pub covered_fraction: f64,
}

/// The largest splat radius accepted, pixels.
pub const MAX_POINT_RADIUS: f64 = 64.0;

const FRONT: [f64; 3] = [0.70, 0.78, 0.93];
const BACK: [f64; 3] = [0.95, 0.62, 0.38];
const CURVE: Rgb = [30, 60, 160];
const WIRE: Rgb = [45, 45, 55];
const BOUNDARY: Rgb = [215, 30, 30];
const NON_MANIFOLD: Rgb = [200, 0, 200];
const PALETTE: [Rgb; 6] = [[245, 165, 0], [20, 150, 60], [0, 150, 200], [150, 50, 200], [120, 80, 20], [20, 170, 150]];

fn check_indices(
    what: &'static str,
    points: usize,
    items: impl Iterator<Item = (usize, u32)>,
) -> Result<(), RenderError> {
    for (item, index) in items {
        if index as usize >= points {
            return Err(RenderError::IndexOutOfRange { what, item, index, points });
        }
    }
    Ok(())
}

/// Renders `data` (and `overlay`, if any) as module docs describe.
///
/// # Errors
/// [`RenderError`]: a bad image size, no points, non-finite coordinates, indices out of range.
pub fn render(
    data: &Dataset,
    overlay: Option<&Overlay>,
    params: &RenderParams,
) -> Result<(Image, RenderReport), RenderError> {
    let (w, h) = (params.width, params.height);
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        return Err(RenderError::BadSize { width: w, height: h });
    }
    if let Some(radius) = params.point_radius {
        if !(radius > 0.0 && radius <= MAX_POINT_RADIUS) {
            return Err(RenderError::BadPointRadius { radius });
        }
    }
    let pts = &data.cloud.positions;
    if pts.is_empty() {
        return Err(RenderError::NoPoints);
    }
    if let Some(point) = crate::types::first_non_finite(pts) {
        return Err(RenderError::NonFinite { point });
    }
    let n = pts.len();
    check_indices("triangle", n, data.triangles.iter().enumerate().flat_map(|(f, t)| t.iter().map(move |&i| (f, i))))?;
    check_indices("edge", n, data.edges.iter().enumerate().flat_map(|(e, t)| t.iter().map(move |&i| (e, i))))?;
    check_indices(
        "polyline",
        n,
        data.polylines.iter().enumerate().flat_map(|(l, p)| p.indices.iter().map(move |&i| (l, i))),
    )?;
    if let Some(o) = overlay {
        if let Some(point) = crate::types::first_non_finite(&o.points) {
            return Err(RenderError::NonFinite { point });
        }
        let m = o.points.len();
        check_indices(
            "overlay",
            m,
            o.polylines.iter().enumerate().flat_map(|(l, p)| p.indices.iter().map(move |&i| (l, i))),
        )?;
        check_indices("overlay", m, o.edges.iter().enumerate().flat_map(|(e, t)| t.iter().map(move |&i| (e, i))))?;
    }
    let mut all: Vec<Point3> = pts.clone();
    if let Some(o) = overlay {
        all.extend_from_slice(&o.points);
    }
    let cam = Camera::fit(params.view, &all, w, h);
    let proj: Vec<camera::Projected> = pts.iter().map(|&p| cam.project(p)).collect();
    let (dmin, dmax) =
        proj.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| (a.min(q.depth), b.max(q.depth)));
    let range = (dmax - dmin).max(1e-12 * (1.0 + dmax.abs()));
    let light = (-cam.forward + cam.up * 0.6 - cam.right * 0.4).normalize();
    let shade = |normal: Vector3, base: [f64; 3]| -> [f64; 3] {
        let i = 0.3 + 0.7 * normal.dot(light).abs();
        base.map(|c| c * i)
    };
    let mut canvas = Canvas::new(w, h, params.background);
    let mut report = RenderReport::default();
    if !data.triangles.is_empty() {
        let face_normal = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|i| pts[i as usize]);
            (b - a).cross(c - a)
        };
        let vertex_normals: Vec<Vector3> = if params.shading == Shading::Smooth {
            let mut vn = vec![Vector3::ZERO; n];
            for t in &data.triangles {
                let f = face_normal(t);
                for &i in t {
                    vn[i as usize] += f;
                }
            }
            vn.into_iter().map(|v| v.normalize_or_zero()).collect()
        } else {
            Vec::new()
        };
        for t in &data.triangles {
            let f = face_normal(t).normalize_or_zero();
            let front = f.dot(cam.forward) <= 0.0;
            let base = if front { FRONT } else { BACK };
            let colors = match params.shading {
                Shading::Flat => [shade(f, base); 3],
                Shading::Smooth => t.map(|i| {
                    let v = vertex_normals[i as usize];
                    shade(if v == Vector3::ZERO { f } else { v }, base)
                }),
            };
            canvas.triangle(t.map(|i| proj[i as usize]), colors);
        }
        report.triangles = data.triangles.len();
        // Edge uses, for the wireframe and the boundary / non-manifold highlights.
        let mut edges: Vec<(u32, u32)> = data
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .filter(|(a, b)| a != b)
            .collect();
        edges.sort_unstable();
        // Lines on a surface win against it within the depth of a few pixels at a 45° slope.
        let bias = 3.0 / cam.scale();
        let mut highlighted = Vec::new();
        let mut k = 0;
        while k < edges.len() {
            let mut j = k + 1;
            while j < edges.len() && edges[j] == edges[k] {
                j += 1;
            }
            let (a, b) = edges[k];
            if params.wireframe {
                canvas.line(proj[a as usize], proj[b as usize], 1.0, bias, WIRE);
                report.segments += 1;
            }
            match j - k {
                1 => highlighted.push((a, b, BOUNDARY)),
                2 => {}
                _ => highlighted.push((a, b, NON_MANIFOLD)),
            }
            k = j;
        }
        for (a, b, color) in highlighted {
            canvas.line(proj[a as usize], proj[b as usize], 2.5, 2.0 * bias, color);
            if color == BOUNDARY {
                report.boundary_edges += 1;
            } else {
                report.non_manifold_edges += 1;
            }
        }
    } else {
        let (x0, x1, y0, y1) = proj
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY), |(a, b, c, d), q| {
                (a.min(q.x), b.max(q.x), c.min(q.y), d.max(q.y))
            });
        let area = ((x1 - x0).max(1.0) * (y1 - y0).max(1.0)).max(1.0);
        let radius = params.point_radius.unwrap_or_else(|| (0.6 * (area / n as f64).sqrt()).clamp(0.75, 6.0));
        let normals = data.cloud.normals.as_ref().filter(|v| v.len() == n);
        for (i, q) in proj.iter().enumerate() {
            let c = match normals {
                Some(nv) => {
                    let v = nv[i].normalize_or_zero();
                    shade(v, if v.dot(cam.forward) <= 0.0 { FRONT } else { BACK })
                }
                None => {
                    let near = 1.0 - 0.55 * (q.depth - dmin) / range;
                    [0.45 * near, 0.55 * near, 0.78 * near]
                }
            };
            canvas.splat(*q, radius, c.map(|x| x.clamp(0.0, 1.0).mul_add(255.0, 0.5) as u8));
        }
        report.points = n;
        report.point_radius = radius;
    }
    let curve_bias = 2e-2 * range;
    for [a, b] in &data.edges {
        canvas.line(proj[*a as usize], proj[*b as usize], 1.5, curve_bias, CURVE);
        report.segments += 1;
    }
    report.segments += draw_polylines(&mut canvas, &proj, &data.polylines, 1.5, curve_bias, |_| CURVE);
    if let Some(o) = overlay {
        let op: Vec<camera::Projected> = o.points.iter().map(|&p| cam.project(p)).collect();
        let bias = 0.15 * range;
        report.segments += draw_polylines(&mut canvas, &op, &o.polylines, 3.0, bias, |l| PALETTE[l % PALETTE.len()]);
        for [a, b] in &o.edges {
            canvas.line(op[*a as usize], op[*b as usize], 3.0, bias, PALETTE[0]);
            report.segments += 1;
        }
    }
    report.covered_fraction = canvas.covered as f64 / (f64::from(w) * f64::from(h));
    Ok((Image { width: w, height: h, rgb: canvas.rgb }, report))
}

fn draw_polylines(
    canvas: &mut Canvas,
    proj: &[camera::Projected],
    lines: &[Polyline],
    width: f64,
    bias: f64,
    color: impl Fn(usize) -> Rgb,
) -> usize {
    let mut segments = 0;
    for (l, line) in lines.iter().enumerate() {
        let m = line.indices.len();
        let steps = if line.closed && m > 2 { m } else { m.saturating_sub(1) };
        for s in 0..steps {
            let (a, b) = (line.indices[s], line.indices[(s + 1) % m]);
            canvas.line(proj[a as usize], proj[b as usize], width, bias, color(l));
            segments += 1;
        }
    }
    segments
}

/// Writes `image` as an 8-bit RGB PNG, atomically (temporary file, then rename).
///
/// # Errors
/// [`IoError::Os`] when the file cannot be written or the encoder fails.
pub fn write_png(path: &Path, image: &Image) -> Result<(), IoError> {
    crate::io::atomic::write_atomic(path, |w| {
        let mut encoder = png::Encoder::new(w, image.width, image.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let to_io = |e: png::EncodingError| IoError::os(path, std::io::Error::other(e));
        let mut writer = encoder.write_header().map_err(to_io)?;
        writer.write_image_data(&image.rgb).map_err(to_io)?;
        writer.finish().map_err(to_io)
    })
}
