//! A thicker Delaunay cover: besides its fan, every point contributes, across each edge of its
//! fan's rim, the triangle on the other side in the Delaunay triangulation of its projected
//! neighbours (the edge's Delaunay *mate*: the neighbour beyond the edge that sees it under the
//! largest angle).
//!
//! Why: where five or more points are nearly cocircular around a large empty circle, each of
//! them triangulates the empty polygon differently in its own tangent plane, and the triangle
//! covering the middle can be in none of their fans (seen on a 1M-point random torus: a hole in
//! the cover of about 1.7 spacings, two spacings from the nearest point). The mate triangles are
//! the second ring of each point's local triangulation, so every point also covers the region
//! just beyond its fan and such holes close. They are Delaunay triangles of nearby points, hence
//! chords close to the surface, like the fans; they only thicken the barrier.

use rayon::prelude::*;

use crate::local_delaunay::DelaunayNeighbourhoods;
use crate::surface::SurfaceSample;

/// The mate triangles of every point (sorted index triples, deduplicated, ascending).
pub(crate) fn mate_triangles(sample: &SurfaceSample, d: &DelaunayNeighbourhoods) -> Vec<[u32; 3]> {
    let points = sample.points();
    let mut all: Vec<[u32; 3]> = (0..points.len())
        .into_par_iter()
        .flat_map_iter(|i| {
            let f = sample.frames[i];
            let proj = |j: u32| {
                let v = points[j as usize] - points[i];
                (v.dot(f.tangent1), v.dot(f.tangent2))
            };
            let knn = sample.neighbourhoods.of(i);
            let mut out = Vec::new();
            for [_, a, b] in d.fan(i) {
                let (pa, pb) = (proj(a), proj(b));
                // Side of i (the origin) relative to the line a→b.
                let side = |q: (f64, f64)| (pb.0 - pa.0) * (q.1 - pa.1) - (pb.1 - pa.1) * (q.0 - pa.0);
                let own = side((0.0, 0.0));
                let mut best: Option<(f64, u32)> = None;
                for &x in knn {
                    if x == a || x == b || x as usize == i {
                        continue;
                    }
                    let px = proj(x);
                    let s = side(px);
                    if s == 0.0 || (s > 0.0) == (own > 0.0) {
                        continue;
                    }
                    let (ux, uy, vx, vy) = (pa.0 - px.0, pa.1 - px.1, pb.0 - px.0, pb.1 - px.1);
                    let (nu, nv) = ((ux * ux + uy * uy).sqrt(), (vx * vx + vy * vy).sqrt());
                    if nu == 0.0 || nv == 0.0 {
                        continue;
                    }
                    let cos = (ux * vx + uy * vy) / (nu * nv);
                    if best.is_none_or(|(c, j)| cos < c || (cos == c && x < j)) {
                        best = Some((cos, x));
                    }
                }
                if let Some((_, x)) = best {
                    let mut t = [a, b, x];
                    t.sort_unstable();
                    out.push(t);
                }
            }
            out
        })
        .collect();
    all.par_sort_unstable();
    all.dedup();
    all
}
