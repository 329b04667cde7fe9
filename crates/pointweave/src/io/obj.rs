//! Wavefront OBJ reading and writing (own parser).
//!
//! # Reading
//!
//! * `v x y z [w]` — a vertex (`w` is ignored); `v x y z r g b` — a vertex with a colour given as
//!   floats in 0..=1 (the MeshLab convention), stored as `round(255·c)`. Colours are kept only
//!   when every vertex has one; mixing coloured and uncoloured vertices is an error.
//! * `vn x y z` — a normal; `vt u [v [w]]` — a texture coordinate (`v` defaults to 0, `w` is
//!   ignored).
//! * `f` — a polygon of at least three references in the forms `i`, `i/j`, `i//k`, `i/j/k`
//!   (vertex / texture / normal, 1-based; negative indices count back from the last element
//!   defined so far). Polygons are fan-triangulated: `(0, 1, 2), (0, 2, 3), …`. References must
//!   point at elements defined earlier in the file.
//! * `l` — a polyline of at least two vertex references (`i` or `i/j`). When its last index
//!   equals its first (and it has at least three references) it becomes `closed: true` without
//!   the repeated index.
//! * `\` at the end of a line continues the statement on the next line; `#` starts a comment.
//!   `g`, `o`, `s`, `usemtl`, `mtllib` and any other statement are ignored.
//!
//! **Per-vertex normals and texture coordinates.** pointweave stores one normal and one texture
//! coordinate per vertex, while OBJ faces may pair a vertex with different `vn`/`vt` entries.
//! When faces reference normals, vertex `i` gets the normal of the **first** face reference that
//! pairs `i` with a normal (later references to other normals are ignored). A vertex that no
//! face pairs with a normal takes `vn` number `i` when the file has exactly as many `vn` as `v`
//! lines, and the zero vector otherwise. When no face references a normal, normals are kept only
//! if there is exactly one `vn` per `v` (paired by position, the common point-cloud export) and
//! dropped otherwise. Texture coordinates follow the same rules (`[0, 0]` for unpaired vertices).
//!
//! # Writing
//!
//! `v` lines (with `r g b` in 0..=1 when the cloud has colours), `vn` per vertex when it has
//! normals, `vt` per vertex when there are texture coordinates, `f` triangles referencing the
//! same index for all three (`i`, `i/i`, `i//i` or `i/i/i`), `l` for polylines (a closed
//! polyline repeats its first index) and two-vertex `l` lines for edges (they read back as
//! two-vertex polylines). Numbers are written as the shortest decimal that parses back to the
//! same `f64`, so positions, normals and texture coordinates round-trip exactly.

use std::io::Write;
use std::path::Path;

use super::atomic::{os_err, write_atomic};
use super::par_text::write_items;
use super::xyz::text;
use super::{Dataset, IoError, WriteOptions};
use crate::types::{Point3, PointCloud, Polyline, Vector3};

/// One logical statement: its first physical line and its text (continuations joined).
struct Statement {
    line: usize,
    text: String,
}

/// Splits the file into statements, joining `\`-continued lines.
fn statements(path: &Path, bytes: &[u8]) -> Result<Vec<Statement>, IoError> {
    let mut out = Vec::new();
    let mut pending: Option<Statement> = None;
    for (number, _, raw) in text::lines(bytes) {
        let line = text::utf8(path, number, raw)?;
        let line = match line.find('#') {
            Some(i) => &line[..i],
            None => line,
        };
        let trimmed = line.trim_end();
        let (body, continues) = match trimmed.strip_suffix('\\') {
            Some(b) => (b, true),
            None => (trimmed, false),
        };
        let st = pending.get_or_insert_with(|| Statement { line: number, text: String::new() });
        st.text.push(' ');
        st.text.push_str(body);
        if !continues {
            let st = pending.take().unwrap_or(Statement { line: number, text: String::new() });
            if !st.text.trim().is_empty() {
                out.push(st);
            }
        }
    }
    if let Some(st) = pending {
        if !st.text.trim().is_empty() {
            out.push(st);
        }
    }
    Ok(out)
}

fn plural(kind: &str) -> &str {
    match kind {
        "vertex" => "vertices",
        "normal" => "normals",
        _ => "texture coordinates",
    }
}

/// Resolves a 1-based or negative OBJ index against `defined` elements.
fn resolve(
    path: &Path,
    location: &dyn Fn() -> String,
    token: &str,
    kind: &str,
    defined: usize,
) -> Result<u32, IoError> {
    let value: i64 = token.parse().map_err(|_| {
        IoError::malformed(
            path,
            location(),
            format!("expected an integer {kind} index, found `{}`", text::shown(token)),
        )
    })?;
    let resolved = if value > 0 {
        value - 1
    } else if value < 0 {
        defined as i64 + value
    } else {
        return Err(IoError::malformed(
            path,
            location(),
            format!("{kind} index 0 is invalid (OBJ indices start at 1)"),
        ));
    };
    if resolved < 0 || resolved >= defined as i64 || resolved > u32::MAX as i64 {
        return Err(IoError::malformed(
            path,
            location(),
            format!("{kind} index {value} is out of range ({defined} {} defined so far)", plural(kind)),
        ));
    }
    Ok(resolved as u32)
}

/// A parsed face or line reference: vertex, optional texture coordinate, optional normal.
type Reference = (u32, Option<u32>, Option<u32>);

fn parse_reference(
    path: &Path,
    location: &dyn Fn() -> String,
    token: &str,
    counts: (usize, usize, usize),
) -> Result<Reference, IoError> {
    let mut parts = token.split('/');
    let v = resolve(path, location, parts.next().unwrap_or(""), "vertex", counts.0)?;
    let t = match parts.next() {
        Some("") | None => None,
        Some(s) => Some(resolve(path, location, s, "texture coordinate", counts.1)?),
    };
    let n = match parts.next() {
        Some("") | None => None,
        Some(s) => Some(resolve(path, location, s, "normal", counts.2)?),
    };
    if parts.next().is_some() {
        return Err(IoError::malformed(
            path,
            location(),
            format!("reference `{}` has more than three parts", text::shown(token)),
        ));
    }
    Ok((v, t, n))
}

fn parse_numbers<const N: usize>(
    path: &Path,
    location: &dyn Fn() -> String,
    tokens: &[&str],
    names: [&str; N],
) -> Result<[f64; N], IoError> {
    let mut out = [0.0; N];
    for (i, name) in names.iter().enumerate() {
        out[i] = text::parse_f64(path, location, tokens[i], name)?;
    }
    Ok(out)
}

/// Attribute values paired with vertices through face references, first reference wins.
fn per_vertex<T: Copy>(
    values: &[T],
    assigned: &[Option<u32>],
    referenced: bool,
    vertices: usize,
    zero: T,
) -> Option<Vec<T>> {
    if values.is_empty() {
        return None;
    }
    let by_position = values.len() == vertices;
    if !referenced {
        return by_position.then(|| values.to_vec());
    }
    Some(
        assigned
            .iter()
            .enumerate()
            .map(|(i, a)| match a {
                Some(j) => values[*j as usize],
                None if by_position => values[i],
                None => zero,
            })
            .collect(),
    )
}

/// Reads an OBJ file.
///
/// # Errors
/// [`IoError::Os`] when the file cannot be read; [`IoError::Malformed`] naming the line (and the
/// face, polyline or vertex) for an empty file, non-UTF-8 text, non-numeric tokens, wrong value
/// counts, a non-finite vertex coordinate, index 0, an index past the elements defined so far,
/// a face with fewer than three or a polyline with fewer than two references, and colours on
/// some vertices only.
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    let bytes = text::read_nonempty(path, "vertices")?;
    let mut positions: Vec<Point3> = Vec::new();
    let mut colors: Vec<[u8; 3]> = Vec::new();
    let mut normals: Vec<Vector3> = Vec::new();
    let mut texcoords: Vec<[f64; 2]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut polylines: Vec<Polyline> = Vec::new();
    let mut vertex_normal: Vec<Option<u32>> = Vec::new();
    let mut vertex_texcoord: Vec<Option<u32>> = Vec::new();
    let (mut normals_referenced, mut texcoords_referenced) = (false, false);
    let mut first_uncoloured: Option<usize> = None;
    let mut face_count = 0usize;
    let mut refs: Vec<Reference> = Vec::new();
    for st in statements(path, &bytes)? {
        let tokens: Vec<&str> = st.text.split_ascii_whitespace().collect();
        let Some((&keyword, args)) = tokens.split_first() else { continue };
        let line = st.line;
        match keyword {
            "v" => {
                let index = positions.len();
                let location = || format!("vertex {} (line {line})", index + 1);
                if !matches!(args.len(), 3 | 4 | 6) {
                    return Err(IoError::malformed(
                        path,
                        location(),
                        format!("expected `v x y z [w]` or `v x y z r g b`, found {} values", args.len()),
                    ));
                }
                let [x, y, z] = parse_numbers(path, &location, args, ["x", "y", "z"])?;
                let p = Point3::new(x, y, z);
                if !p.is_finite() {
                    return Err(IoError::malformed(path, location(), format!("non-finite coordinate ({x}, {y}, {z})")));
                }
                if args.len() == 4 {
                    parse_numbers(path, &location, &args[3..], ["w"])?;
                }
                if args.len() == 6 {
                    if first_uncoloured.is_some() || (colors.len() < positions.len()) {
                        return Err(IoError::malformed(
                            path,
                            location(),
                            format!("vertex has a colour but vertex {} has none", first_uncoloured.unwrap_or(0) + 1),
                        ));
                    }
                    let rgb = parse_numbers(path, &location, &args[3..], ["red", "green", "blue"])?;
                    let mut c = [0u8; 3];
                    for (k, v) in rgb.iter().enumerate() {
                        if !(0.0..=1.0).contains(v) {
                            return Err(IoError::malformed(
                                path,
                                location(),
                                format!("colour component {v} is outside 0..=1"),
                            ));
                        }
                        c[k] = (v * 255.0).round() as u8;
                    }
                    colors.push(c);
                } else {
                    if !colors.is_empty() {
                        return Err(IoError::malformed(
                            path,
                            location(),
                            "vertex has no colour but earlier vertices have one".to_string(),
                        ));
                    }
                    first_uncoloured.get_or_insert(index);
                }
                positions.push(p);
                vertex_normal.push(None);
                vertex_texcoord.push(None);
            }
            "vn" => {
                let location = || format!("normal {} (line {line})", normals.len() + 1);
                if args.len() != 3 {
                    return Err(IoError::malformed(
                        path,
                        location(),
                        format!("expected `vn x y z`, found {} values", args.len()),
                    ));
                }
                let [x, y, z] = parse_numbers(path, &location, args, ["nx", "ny", "nz"])?;
                normals.push(Vector3::new(x, y, z));
            }
            "vt" => {
                let location = || format!("texture coordinate {} (line {line})", texcoords.len() + 1);
                if !(1..=3).contains(&args.len()) {
                    return Err(IoError::malformed(
                        path,
                        location(),
                        format!("expected `vt u [v [w]]`, found {} values", args.len()),
                    ));
                }
                let [u] = parse_numbers(path, &location, args, ["u"])?;
                let v = if args.len() >= 2 { parse_numbers(path, &location, &args[1..], ["v"])?[0] } else { 0.0 };
                if args.len() == 3 {
                    parse_numbers(path, &location, &args[2..], ["w"])?;
                }
                texcoords.push([u, v]);
            }
            "f" => {
                face_count += 1;
                let location = || format!("face {face_count} (line {line})");
                if args.len() < 3 {
                    return Err(IoError::malformed(
                        path,
                        location(),
                        format!("a face needs at least 3 vertices, found {}", args.len()),
                    ));
                }
                refs.clear();
                let counts = (positions.len(), texcoords.len(), normals.len());
                for token in args {
                    refs.push(parse_reference(path, &location, token, counts)?);
                }
                for &(v, t, n) in &refs {
                    if let Some(n) = n {
                        normals_referenced = true;
                        vertex_normal[v as usize].get_or_insert(n);
                    }
                    if let Some(t) = t {
                        texcoords_referenced = true;
                        vertex_texcoord[v as usize].get_or_insert(t);
                    }
                }
                for k in 1..refs.len() - 1 {
                    triangles.push([refs[0].0, refs[k].0, refs[k + 1].0]);
                }
            }
            "l" => {
                let number = polylines.len() + 1;
                let location = || format!("polyline {number} (line {line})");
                if args.len() < 2 {
                    return Err(IoError::malformed(
                        path,
                        location(),
                        format!("a polyline needs at least 2 vertices, found {}", args.len()),
                    ));
                }
                let counts = (positions.len(), texcoords.len(), normals.len());
                let mut indices = Vec::with_capacity(args.len());
                for token in args {
                    indices.push(parse_reference(path, &location, token, counts)?.0);
                }
                let closed = indices.len() >= 3 && indices.first() == indices.last();
                if closed {
                    indices.pop();
                }
                polylines.push(Polyline { indices, closed });
            }
            _ => {} // g, o, s, usemtl, mtllib, p, curves, ...: ignored
        }
    }
    if positions.is_empty() {
        return Err(IoError::malformed(path, "file", "no vertices (`v` lines)"));
    }
    let n = positions.len();
    let cloud = PointCloud {
        normals: per_vertex(&normals, &vertex_normal, normals_referenced, n, Vector3::ZERO),
        colors: (colors.len() == n).then_some(colors),
        positions,
    };
    Ok(Dataset {
        cloud,
        triangles,
        edges: Vec::new(),
        polylines,
        texcoords: per_vertex(&texcoords, &vertex_texcoord, texcoords_referenced, n, [0.0, 0.0]),
        quantization: None,
    })
}

/// Writes an OBJ file atomically (see the module documentation for the layout).
///
/// # Errors
/// [`IoError::Unsupported`] when attribute arrays or texture coordinates do not have one entry
/// per vertex, a position is not finite, or an index is out of range; [`IoError::Os`] when
/// writing fails.
pub fn write(path: &Path, data: &Dataset, _options: &WriteOptions) -> Result<(), IoError> {
    super::ply::check_for_write(path, data)?;
    let cloud = &data.cloud;
    let n = cloud.len();
    write_atomic(path, |w| {
        let e = os_err(path);
        writeln!(w, "# written by pointweave: {n} vertices, {} triangles", data.triangles.len()).map_err(&e)?;
        // Writing into a Vec<u8> cannot fail: the results of `write!` below are ignored.
        write_items(w, n, |i, buf| {
            let p = cloud.positions[i];
            let _ = write!(buf, "v {} {} {}", p.x, p.y, p.z);
            if let Some(c) = &cloud.colors {
                let c = c[i].map(|v| f64::from(v) / 255.0);
                let _ = write!(buf, " {} {} {}", c[0], c[1], c[2]);
            }
            buf.push(b'\n');
        })
        .map_err(&e)?;
        if let Some(normals) = &cloud.normals {
            write_items(w, normals.len(), |i, buf| {
                let v = normals[i];
                let _ = writeln!(buf, "vn {} {} {}", v.x, v.y, v.z);
            })
            .map_err(&e)?;
        }
        if let Some(texcoords) = &data.texcoords {
            write_items(w, texcoords.len(), |i, buf| {
                let _ = writeln!(buf, "vt {} {}", texcoords[i][0], texcoords[i][1]);
            })
            .map_err(&e)?;
        }
        let (with_t, with_n) = (data.texcoords.is_some(), cloud.normals.is_some());
        write_items(w, data.triangles.len(), |f, buf| {
            buf.push(b'f');
            for i in data.triangles[f].map(|i| i + 1) {
                let _ = match (with_t, with_n) {
                    (false, false) => write!(buf, " {i}"),
                    (true, false) => write!(buf, " {i}/{i}"),
                    (false, true) => write!(buf, " {i}//{i}"),
                    (true, true) => write!(buf, " {i}/{i}/{i}"),
                };
            }
            buf.push(b'\n');
        })
        .map_err(&e)?;
        for p in &data.polylines {
            w.write_all(b"l").map_err(&e)?;
            write_items(w, p.indices.len(), |k, buf| {
                let _ = write!(buf, " {}", p.indices[k] + 1);
            })
            .map_err(&e)?;
            if p.closed {
                if let Some(first) = p.indices.first() {
                    write!(w, " {}", first + 1).map_err(&e)?;
                }
            }
            w.write_all(b"\n").map_err(&e)?;
        }
        for edge in &data.edges {
            writeln!(w, "l {} {}", edge[0] + 1, edge[1] + 1).map_err(&e)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_str(content: &str) -> Result<Dataset, IoError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.obj");
        std::fs::write(&path, content).unwrap();
        read(&path)
    }

    #[test]
    fn faces_in_every_reference_form_with_negative_indices() {
        let d = read_str(
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n\
             f 1/1 2/2 3/3\nf -4//1 -2//1 -1//1\nf 1/1/1 3/3/1 4/1/1\nf 1 2 3 4\n",
        )
        .unwrap();
        assert_eq!(d.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3], [0, 1, 2], [0, 2, 3]]);
        // First reference wins: vertex 4 (index 3) was first paired with vn 1 and vt 1. Vertex 2
        // is never paired with a normal, and there is not one `vn` per `v`: zero vector.
        assert_eq!(d.cloud.normals, Some(vec![Vector3::Z, Vector3::ZERO, Vector3::Z, Vector3::Z]));
        assert_eq!(d.texcoords, Some(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0]]));
    }

    #[test]
    fn polylines_closed_and_open_and_continuations() {
        let d = read_str("v 0 0 0\nv 1 0 0\nv 1 1 0\nl 1 2 \\\n 3 1\nl 1 2\n# c\ng x\ns off\nusemtl m\n").unwrap();
        assert_eq!(
            d.polylines,
            vec![Polyline { indices: vec![0, 1, 2], closed: true }, Polyline { indices: vec![0, 1], closed: false }]
        );
    }

    #[test]
    fn colour_extension_and_point_cloud_normals_by_position() {
        let d = read_str("v 0 0 0 1 0 0.5\nv 1 2 3 0 1 0\nvn 0 0 1\nvn 1 0 0\n").unwrap();
        assert_eq!(d.cloud.colors, Some(vec![[255, 0, 128], [0, 255, 0]]));
        assert_eq!(d.cloud.normals, Some(vec![Vector3::Z, Vector3::X]));
    }

    #[test]
    fn index_errors_name_face_and_index() {
        let e = read_str("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\nf 1 2 0\n").unwrap_err().to_string();
        assert!(e.contains("face 2 (line 5)") && e.contains("index 0"), "{e}");
        let e = read_str("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 7\n").unwrap_err().to_string();
        assert!(e.contains("face 1 (line 4)") && e.contains("vertex index 7"), "{e}");
        let e = read_str("v 0 0 0\nf 1 -2 1\n").unwrap_err().to_string();
        assert!(e.contains("vertex index -2"), "{e}");
    }
}
