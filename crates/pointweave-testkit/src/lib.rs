//! # pointweave-testkit
//!
//! Dev-only helpers for pointweave's tests and benches (`publish = false`): a frozen
//! deterministic PRNG, seeded synthetic samples of known surfaces with their exact normals, small
//! meshes of known topology (and broken ones), brute-force oracles and approximate asserts.
//!
//! Every random generator takes a `seed: u64` and is a pure function of its arguments: the same
//! call gives bit-identical output forever (tests depend on exact sequences; see [`Rng`]).
//!
//! ## [`Rng`]
//!
//! xoshiro256** seeded by SplitMix64. `uniform()` = `(next_u64() >> 11) · 2⁻⁵³` ∈ `[0, 1)`;
//! `range(lo, hi)` = `lo + (hi - lo) · uniform()`; `normal()` = Box–Muller
//! `sqrt(-2 ln(1 - u₁)) cos(2π u₂)` (two draws, nothing cached); `unit_vector()` = `z ∈ U[-1, 1)`,
//! `φ ∈ U[0, 2π)`, `(√(1-z²) cos φ, √(1-z²) sin φ, z)`; `below(n)` = Lemire's unbiased
//! multiply-high; `shuffle` = Fisher–Yates from the end.
//!
//! ## [`shapes`] — point samples ([`shapes::Sample`] = points + true unit normals)
//!
//! | generator | surface | sampling | normals |
//! |---|---|---|---|
//! | [`shapes::sphere`]`(n, r, seed)` | `|p| = r` | uniform by area (`r · unit_vector()`) | `p / |p|` (outward) |
//! | [`shapes::torus`]`(n, R, r, seed)` | `((R + r cos v) cos u, (R + r cos v) sin u, r sin v)` | uniform by area: `u` uniform, `v` by rejection with acceptance `(R + r cos v)/(R + r)` | `(cos v cos u, cos v sin u, sin v)` (outward) |
//! | [`shapes::double_torus`]`(n, seed)` | `F = (x(x-1)²(x-2) + y²)² + z² - 0.01 = 0`, genus 2, `x ∈ [-0.045, 2.045]`, `|y| ≤ 0.592`, `|z| ≤ 0.1` | ≈ uniform by area: uniform points in a thin shell `|F|/|∇F| < 5e-4`, Newton-projected along `∇F` | `∇F / |∇F|` (outward) |
//! | [`shapes::plane_patch`]`(n, seed)` | `[0, 1]² × {0}` | jittered grid, `round(√n)` rows, ±0.35 cell jitter, exactly `n` | `+z` |
//! | [`shapes::disc_height_field`]`(n, seed)` | `z = 0.2 sin(2x) cos(2y)`, `x² + y² ≤ 1` | jittered sunflower spiral, radius `√((i+½)/n)`, golden angle, ±0.25 spacing jitter | `(-f_x, -f_y, 1)/‖·‖` (up) |
//! | [`shapes::disc_with_holes`]`(n, holes, seed)` | same field | `disc_height_field(n, seed)` minus points strictly inside the `xy` circles `([cx, cy], radius)` | up |
//! | [`shapes::uniform_cube`]`(n, seed)` | volume `[0, 1)³` | uniform | none (returns `Vec<Point3>`) |
//! | [`shapes::circle`]`(n, r, seed)` | `x² + y² = r²`, `z = 0` (a curve) | uniform angle | `(cos θ, sin θ, 0)` (outward, in-plane) |
//!
//! Exact residuals for error measurement: [`shapes::torus_signed_distance`],
//! [`shapes::double_torus_implicit`] / [`shapes::double_torus_gradient`], [`shapes::height_field`] /
//! [`shapes::height_field_normal`] (for the sphere, `|p| - r`).
//!
//! Transformations: [`shapes::add_noise`] (i.i.d. `N(0, σ²)` per coordinate, normals kept),
//! [`shapes::scaled`] (about the origin; negative factors flip normals to stay outward),
//! [`shapes::translated`], [`shapes::with_duplicates`] / [`shapes::with_duplicates_traced`]
//! (exact copies of `round(fraction · n)` distinct random points appended).
//!
//! ## [`meshes`] — [`pointweave::TriMesh`]es of known topology
//!
//! [`meshes::tetrahedron`], [`meshes::icosphere`]`(s)` (genus 0), [`meshes::torus_mesh`]`(nu, nv,
//! R, r)` (genus 1), [`meshes::grid_disc`]`(nx, ny)` (one boundary loop),
//! [`meshes::double_torus_mesh`]`()` (genus 2, connected sum of two torus grids); all
//! consistently oriented outward / towards `+z`. Broken ones: [`meshes::with_flipped_face`],
//! [`meshes::with_duplicate_face`], [`meshes::bowtie`] (two triangles sharing one vertex),
//! [`meshes::three_faces_on_edge`].
//!
//! ## [`files`]
//!
//! [`files::write_bytes`] and [`files::assert_malformed`] (a one-line `Malformed` error naming the
//! file, its location and message containing given fragments) for reader tests.
//!
//! ## [`graphs`]
//!
//! [`graphs::random_edges`] (`G(n, p)`), [`graphs::random_outerplanar`] (triangulated polygon with
//! chords deleted, relabelled; returns its Hamiltonian cycle).
//!
//! ## [`oracles`]
//!
//! [`oracles::angle_between_deg`] (oriented, `[0, 180]`), [`oracles::unoriented_angle_deg`]
//! (`[0, 90]`), [`oracles::mean`], [`oracles::median`], [`oracles::quantile`],
//! [`oracles::brute_knn`] (sorted by `(distance², index)`, excluding the query index, exactly the
//! `pointweave::spatial` semantics), [`oracles::brute_knn_query`], [`oracles::brute_ball`],
//! [`oracles::assert_close`]`(a, b, rel, abs)`, [`oracles::assert_points_close`].
//!
//! ## Example
//!
//! ```
//! use pointweave_testkit::{oracles, shapes};
//! let s = shapes::sphere(1000, 2.0, 42);
//! assert_eq!(s.points.len(), 1000);
//! oracles::assert_close(s.points[0].length(), 2.0, 1e-12, 0.0);
//! assert!(oracles::angle_between_deg(s.normals[0], s.points[0]) < 1e-6);
//! ```
#![deny(missing_docs)]

pub mod boundaries;
pub mod curves;
pub mod files;
pub mod graphs;
pub mod meshes;
pub mod oracles;
mod rng;
pub mod shapes;

pub use rng::Rng;
pub use shapes::Sample;
