//! Neighbourhoods: `cargo run -p pointweave --example 02_neighbourhoods -- [IN]`.
//!
//! Builds a kd-tree, computes the 16 nearest neighbours of every point as flat CSR arrays, and
//! the average spacing; checks one point against the brute-force oracle.

use std::path::PathBuf;

use pointweave::neighbourhood::{self, Neighbourhood};
use pointweave::progress::NoProgress;
use pointweave::spatial::{BruteForce, KdTree, SpatialIndex};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let input = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "testdata/bunny.xyz".into()));
    let points = pointweave::io::read(&input)?.cloud.positions;
    let tree = KdTree::new(&points)?;
    let nbhd = neighbourhood::compute(&tree, Neighbourhood::Knn { k: 16 }, &NoProgress)?;
    let spacing = neighbourhood::average_spacing(&tree)?;
    println!("{} points, average spacing {spacing:.6}", points.len());
    println!("neighbours of point 0: {:?}", nbhd.of(0));
    let mut oracle = Vec::new();
    BruteForce::new(&points)?.knn(points[0], 16, f64::INFINITY, Some(0), &mut oracle);
    let same = oracle.iter().map(|n| n.index).eq(nbhd.of(0).iter().copied());
    println!("equal to brute force: {same}");
    Ok(())
}
