//! Smooth averaging of two point clouds (ALGORITHMS.md §9.8.6; thesis Figs. 9.16–9.17).
//!
//! * **Paired** (the same number of points, point `i` of one corresponding to point `i` of the
//!   other): minimise `‖X − P₁‖² + ‖X − P₂‖² + λ‖LX‖²`, that is `(2I + λLᵀL) X = P₁ + P₂`: the
//!   Tikhonov problem on the midpoints `M = (P₁ + P₂)/2` with data weights `ω² = 2` (the two
//!   differ by the constant `½‖P₁ − P₂‖²`). The Laplacian is built on the midpoints. A noise
//!   level σ is each input's; the midpoints carry `σ/√2`, and the budget is converted so.
//! * **Union** (any two scans): the vertex set is both clouds together, the Laplacian is built
//!   on the union (kNN over both), and smoothing pulls the two sheets into one smooth average;
//!   the result has the points of both, first `P₁`'s then `P₂`'s.
//!
//! Oracle: two identical inputs give the same result as smoothing one of them with λ/2 (paired:
//! `(2I + λLᵀL)X = 2P`; union: the copies merge as exact duplicates of multiplicity 2).

use super::kinds::{cloud_laplacian, columns, points_of, CloudStencil};
use super::{smooth, Budget, FixedPoints, SmoothError, SmoothParams, SmoothResult, TikhonovOptions};
use crate::laplacian::WeightKind;
use crate::types::Point3;

/// How the two clouds relate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pairing {
    /// Point `i` of one is point `i` of the other.
    Paired,
    /// No correspondence: smooth the union (the default).
    #[default]
    Union,
}

/// The average and how it was reached.
#[derive(Clone, Debug, PartialEq)]
pub struct AverageResult {
    /// The averaged points: one per pair, or every point of the union (first's, then second's).
    pub points: Vec<Point3>,
    /// The smoothing report.
    pub smoothing: SmoothResult,
}

/// Averages `a` and `b` (module docs) on a `stencil` Laplacian with `kind` weights, within the
/// budget of `params` (its `options.weights` and `options.fixed` are replaced).
///
/// # Errors
/// [`SmoothError::LengthMismatch`] for paired clouds of different sizes; the errors of
/// [`cloud_laplacian`] and [`smooth`].
pub fn average_clouds(
    a: &[Point3],
    b: &[Point3],
    pairing: Pairing,
    stencil: CloudStencil,
    kind: WeightKind,
    params: &SmoothParams,
) -> Result<AverageResult, SmoothError> {
    let mut params = params.clone();
    match pairing {
        Pairing::Paired => {
            if a.len() != b.len() {
                return Err(SmoothError::LengthMismatch { what: "paired points", expected: a.len(), found: b.len() });
            }
            let mid: Vec<Point3> = a.iter().zip(b).map(|(p, q)| (*p + *q) * 0.5).collect();
            let graph = cloud_laplacian(&mid, stencil, kind)?;
            let data = graph.restrict(&columns(&mid));
            let base = graph.weights.clone().unwrap_or_else(|| vec![1.0; data[0].len()]);
            params.options = TikhonovOptions {
                weights: Some(base.iter().map(|w| w * std::f64::consts::SQRT_2).collect()),
                fixed: FixedPoints::default(),
                ..params.options
            };
            if let Budget::Sigma(s) = params.budget {
                params.budget = Budget::Sigma(s / std::f64::consts::SQRT_2);
            }
            params.shape_dim = graph.shape_dim;
            let smoothing = smooth(&graph.laplacian, &data, &params)?;
            let points = points_of(&graph.expand(smoothing.x.clone()));
            Ok(AverageResult { points, smoothing })
        }
        Pairing::Union => {
            let union: Vec<Point3> = a.iter().chain(b).copied().collect();
            let graph = cloud_laplacian(&union, stencil, kind)?;
            let data = graph.restrict(&columns(&union));
            params.options =
                TikhonovOptions { weights: graph.weights.clone(), fixed: FixedPoints::default(), ..params.options };
            params.shape_dim = graph.shape_dim;
            let smoothing = smooth(&graph.laplacian, &data, &params)?;
            let points = points_of(&graph.expand(smoothing.x.clone()));
            Ok(AverageResult { points, smoothing })
        }
    }
}
