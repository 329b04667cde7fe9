//! The linear solve of the meshless parameterization, solver by solver and ordering by ordering
//! (thesis §6.5.2–6.5.3, Figs. 6.2–6.3; ALGORITHMS.md §6.3–§6.5).
//!
//! ```text
//! meshless_solvers [--n 200000] [--natural-max 20000] [--iterative-max 200000] [--seed 1] [--morton]
//! ```
//!
//! The cloud is the testkit disc height field (`shapes::disc_height_field`) with its true
//! normals, shuffled by a seeded permutation (a scanner's order: no locality in the numbering),
//! or with `--morton` renumbered in Z-order after the shuffle (a numbering with locality).
//! `reconstruct::meshless_system` gives the system of the default method (mean value weights on
//! projected Delaunay stars, nonsymmetric); from its pattern the bench also builds the symmetric
//! Dirichlet system of uniform weights on the symmetrized neighbour graph (what a Cholesky
//! factor or CG can solve). Each configuration is solved through
//! `param::convex_combination_map_from_rows` (interior unknowns first, boundary columns to the
//! right-hand side, one factor for both coordinates):
//!
//! * mean value: sparse LU with COLAMD (the default below 50k unknowns), Jacobi-BiCGSTAB
//!   (GoTools' choice), aggregation multigrid with BiCGSTAB (the default from 50k on);
//! * uniform, symmetric: Cholesky with AMD, Cholesky in the input numbering (`--natural-max`
//!   bounds the size where that is tried: its fill grows like n² for a random numbering), Jacobi
//!   CG, LU with COLAMD on the same matrix, and smoothed-aggregation multigrid with CG.
//!
//! Iterative solves run to a relative residual of 1e-10; each result is compared with the
//! direct one of its system (largest coordinate difference). Prints one JSON object per line and
//! a markdown table.

use std::time::Instant;

use pointweave::linalg::{CsrMatrix, FillOrdering, IterativeParams, SolverChoice, SolverParams};
use pointweave::param::convex_combination_map_from_rows;
use pointweave::progress::NoProgress;
use pointweave::reconstruct::{meshless_system, MeshlessParams};
use pointweave::Point3;
use pointweave_testkit::shapes;
use pointweave_testkit::Rng;
use serde_json::json;

fn arg(args: &[String], name: &str, default: usize) -> usize {
    args.windows(2).find(|w| w[0] == name).and_then(|w| w[1].parse().ok()).unwrap_or(default)
}

/// Uniform weights on the symmetrized pattern of `rows` (free rows only; fixed rows stay empty).
fn symmetric_rows(rows: &CsrMatrix, fixed: &[u32]) -> CsrMatrix {
    let n = rows.rows();
    let mut is_fixed = vec![false; n];
    for &f in fixed {
        is_fixed[f as usize] = true;
    }
    let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); n];
    for i in 0..n {
        for &j in rows.row(i).0 {
            if j as usize != i {
                adjacency[i].push(j);
                adjacency[j as usize].push(i as u32);
            }
        }
    }
    CsrMatrix::from_rows(
        n,
        (0..n).map(|i| {
            if is_fixed[i] {
                return Vec::new();
            }
            let mut nb = adjacency[i].clone();
            nb.sort_unstable();
            nb.dedup();
            let mut row = vec![(i as u32, nb.len() as f64)];
            row.extend(nb.iter().map(|&j| (j, -1.0)));
            row
        }),
    )
    .expect("columns in range")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n = arg(&args, "--n", 200_000);
    let natural_max = arg(&args, "--natural-max", 20_000);
    let iterative_max = arg(&args, "--iterative-max", 200_000);
    let seed = arg(&args, "--seed", 1) as u64;
    let sample = shapes::disc_height_field(n, seed);
    // Shuffle (Fisher–Yates with the testkit RNG).
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = Rng::new(seed ^ 0x5eed);
    for i in (1..n).rev() {
        let j = (rng.uniform() * (i + 1) as f64) as usize;
        order.swap(i, j.min(i));
    }
    if args.iter().any(|a| a == "--morton") {
        // Spatial (Z-order) numbering instead of the scanner's.
        let shuffled: Vec<Point3> = order.iter().map(|&i| sample.points[i]).collect();
        let z = pointweave::spatial::morton::order(&shuffled);
        order = z.iter().map(|&k| order[k as usize]).collect();
    }
    let points: Vec<Point3> = order.iter().map(|&i| sample.points[i]).collect();
    let normals: Vec<Point3> = order.iter().map(|&i| sample.normals[i]).collect();
    let t = Instant::now();
    let system = meshless_system(&points, Some(&normals), &MeshlessParams::default(), &NoProgress).expect("system");
    let system_seconds = t.elapsed().as_secs_f64();
    let symmetric = symmetric_rows(&system.rows, &system.fixed);
    let iterative = IterativeParams { tolerance: 1e-10, max_iterations: None };
    let configs: Vec<(&str, &CsrMatrix, SolverChoice, FillOrdering)> = vec![
        ("mean value", &system.rows, SolverChoice::Lu, FillOrdering::Amd),
        ("mean value", &system.rows, SolverChoice::Bicgstab, FillOrdering::Amd),
        ("mean value", &system.rows, SolverChoice::Multigrid, FillOrdering::Amd),
        ("uniform (symmetric)", &symmetric, SolverChoice::Cholesky, FillOrdering::Amd),
        ("uniform (symmetric)", &symmetric, SolverChoice::Cholesky, FillOrdering::Natural),
        ("uniform (symmetric)", &symmetric, SolverChoice::ConjugateGradient, FillOrdering::Amd),
        ("uniform (symmetric)", &symmetric, SolverChoice::Lu, FillOrdering::Amd),
        ("uniform (symmetric)", &symmetric, SolverChoice::Multigrid, FillOrdering::Amd),
    ];
    let mut reference: Vec<(&str, Vec<[f64; 2]>)> = Vec::new();
    let mut table = vec![
        "| system | solver | ordering | seconds (factor + solve) | factor nonzeros | iterations | max difference to the direct solve |".to_string(),
        "|---|---|---|---:|---:|---:|---:|".to_string(),
    ];
    for (system_name, rows, choice, ordering) in configs {
        let ordering_name = match (choice, ordering) {
            (SolverChoice::Lu, _) => "COLAMD",
            (SolverChoice::Cholesky, FillOrdering::Amd) => "AMD",
            (SolverChoice::Cholesky, FillOrdering::Natural) => "input (shuffled)",
            _ => "—",
        };
        if matches!(choice, SolverChoice::Bicgstab | SolverChoice::ConjugateGradient) && n > iterative_max {
            table.push(format!("| {system_name} | {} | — | skipped (n > {iterative_max}) | | | |", choice.name()));
            continue;
        }
        if ordering == FillOrdering::Natural && choice == SolverChoice::Cholesky && n > natural_max {
            table.push(format!(
                "| {system_name} | {} | {ordering_name} | skipped (n > {natural_max}) | | | |",
                choice.name()
            ));
            continue;
        }
        let params = SolverParams { choice, ordering, iterative, ..SolverParams::default() };
        let t = Instant::now();
        let map = convex_combination_map_from_rows(rows, &system.fixed, &system.positions, &params);
        let seconds = t.elapsed().as_secs_f64();
        match map {
            Ok(map) => {
                let direct = matches!(choice, SolverChoice::Lu | SolverChoice::Cholesky);
                let diff = reference.iter().find(|(s, _)| *s == system_name).map(|(_, uv)| {
                    uv.iter()
                        .zip(&map.uv)
                        .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
                        .fold(0.0f64, f64::max)
                });
                if direct && diff.is_none() {
                    reference.push((system_name, map.uv.clone()));
                }
                let r = &map.solve;
                println!(
                    "{}",
                    json!({"n": n, "system": system_name, "solver": choice.name(), "ordering": ordering_name,
                           "seconds": seconds, "factor_seconds": r.factor_seconds, "solve_seconds": r.solve_seconds,
                           "factor_nonzeros": r.factor_nonzeros, "iterations": r.iterations,
                           "relative_residual": r.relative_residual, "max_difference": diff,
                           "unknowns": r.unknowns, "nonzeros": r.nonzeros, "system_seconds": system_seconds})
                );
                table.push(format!(
                    "| {system_name} | {} | {ordering_name} | {seconds:.2} ({:.2} + {:.2}) | {} | {} | {} |",
                    choice.name(),
                    r.factor_seconds,
                    r.solve_seconds,
                    r.factor_nonzeros.map(|z| z.to_string()).unwrap_or_else(|| "—".into()),
                    if r.iterations.is_empty() { "—".into() } else { format!("{:?}", r.iterations) },
                    diff.map(|d| format!("{d:.1e}")).unwrap_or_else(|| "(reference)".into()),
                ));
            }
            Err(e) => {
                table.push(format!("| {system_name} | {} | {ordering_name} | failed: {e} | | | |", choice.name()))
            }
        }
    }
    println!(
        "\nn = {n} (shuffled), {} boundary points, {} fallback points, system built in {system_seconds:.2} s\n",
        system.fixed.len(),
        system.fallback_points
    );
    for line in table {
        println!("{line}");
    }
}
