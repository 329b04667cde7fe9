//! Consistent orientation of the triangles of a mesh: flip triangles so that every interior edge
//! is used in opposite directions by its two triangles, as a 2-manifold orientation requires.
//!
//! Each connected component (through edges used by exactly two triangles) is walked breadth
//! first from its smallest face; a neighbour across an edge that both use in the same direction
//! is flipped. If the walk meets a face whose required orientation contradicts the one it
//! already has, the component is not orientable (a Möbius strip) and the error names that face.
//! Each component then keeps the orientation that most of its input faces had (ties: the
//! smallest face's), so the fewest faces change. Edges used by more than two triangles do not
//! propagate. O(F).

use super::{MeshError, MeshTopology};
use crate::types::TriMesh;

/// A consistently oriented copy of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Reoriented {
    /// The mesh with some triangles reversed (`[a, b, c]` → `[a, c, b]`).
    pub mesh: TriMesh,
    /// How many triangles were reversed.
    pub flipped_faces: usize,
}

/// Orients `mesh` consistently (module docs).
///
/// # Errors
/// [`MeshError`] from the topology, or [`MeshError::NonOrientable`] naming a face where the
/// orientation contradicts itself.
pub fn orient_consistently(mesh: &TriMesh) -> Result<Reoriented, MeshError> {
    let topology = MeshTopology::new(mesh)?;
    let f = mesh.triangles.len();
    // flip[g]: Some(whether g is reversed relative to its component's start face).
    let mut flip: Vec<Option<bool>> = vec![None; f];
    let mut members: Vec<Vec<u32>> = Vec::new();
    let mut queue = std::collections::VecDeque::new();
    for start in 0..f {
        if flip[start].is_some() {
            continue;
        }
        let c = members.len();
        members.push(Vec::new());
        flip[start] = Some(false);
        queue.push_back(start as u32);
        while let Some(g) = queue.pop_front() {
            let g = g as usize;
            members[c].push(g as u32);
            let fg = flip[g].expect("queued faces have an orientation");
            for &e in &topology.face_edges(g) {
                let uses = topology.edge_uses(e as usize);
                let [a, b] = uses else { continue };
                let (this, other) = if a.face as usize == g { (a, b) } else { (b, a) };
                if other.face as usize == g {
                    continue;
                }
                // Consistent as stored when the two uses run in opposite directions.
                let want = fg ^ (this.forward == other.forward);
                match flip[other.face as usize] {
                    None => {
                        flip[other.face as usize] = Some(want);
                        queue.push_back(other.face);
                    }
                    Some(have) if have != want => return Err(MeshError::NonOrientable { face: other.face as usize }),
                    Some(_) => {}
                }
            }
        }
    }
    let mut triangles = mesh.triangles.clone();
    let mut flipped_faces = 0;
    for faces in &members {
        let reversed = faces.iter().filter(|&&g| flip[g as usize] == Some(true)).count();
        // Keep the majority's orientation: reverse the `true` faces, or else all the others.
        let flip_true = 2 * reversed <= faces.len();
        for &g in faces {
            if flip[g as usize] == Some(flip_true) {
                let t = &mut triangles[g as usize];
                t.swap(1, 2);
                flipped_faces += 1;
            }
        }
    }
    Ok(Reoriented { mesh: TriMesh { vertices: mesh.vertices.clone(), triangles }, flipped_faces })
}
