//! Benchmarks of file reading and writing.
//!
//! Fixtures are generated once into a fresh directory under the system temporary directory (removed
//! at the end): a 1M-point binary little-endian PLY with `float x, y, z, nx, ny, nz` (the common
//! scanner layout, read through the fixed-record fast path), the same points written by
//! pointweave (doubles), and a 100k-point ascii PLY and OFF.
//!
//! Run with `cargo bench -p pointweave-benches --bench io`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use divan::counter::ItemsCount;
use divan::Bencher;
use pointweave::io::{off, ply, Dataset, WriteOptions};
use pointweave::{Point3, PointCloud, Vector3};

const MILLION: usize = 1_000_000;
const HUNDRED_K: usize = 100_000;

fn main() {
    divan::main();
    if let Some(dir) = DIR.get() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

static DIR: OnceLock<PathBuf> = OnceLock::new();

fn dir() -> &'static Path {
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("pointweave-bench-io-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("create bench directory");
        d
    })
}

/// Points on a unit sphere (golden-angle spiral) with their normals: deterministic, no RNG.
fn sphere(n: usize) -> Dataset {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let normals: Vec<Vector3> = (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let t = golden * i as f64;
            Vector3::new(r * t.cos(), r * t.sin(), z)
        })
        .collect();
    let positions: Vec<Point3> = normals.iter().map(|n| *n * 10.0).collect();
    let mut cloud = PointCloud::from_positions(positions);
    cloud.normals = Some(normals);
    Dataset::from_cloud(cloud)
}

/// A binary little-endian PLY with `float x y z nx ny nz`, written by hand.
fn float_ply_1m() -> &'static Path {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        let data = sphere(MILLION);
        let mut bytes = format!(
            "ply\nformat binary_little_endian 1.0\ncomment bench fixture\nelement vertex {MILLION}\n\
             property float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\nend_header\n"
        )
        .into_bytes();
        bytes.reserve(MILLION * 24);
        let normals = data.cloud.normals.as_deref().unwrap_or_default();
        for (p, n) in data.cloud.positions.iter().zip(normals) {
            for v in [p.x, p.y, p.z, n.x, n.y, n.z] {
                bytes.extend_from_slice(&(v as f32).to_le_bytes());
            }
        }
        let path = dir().join("float-1m.ply");
        std::fs::write(&path, bytes).expect("write fixture");
        path
    })
}

fn written(name: &str, n: usize, ascii: bool) -> PathBuf {
    let path = dir().join(name);
    if !path.exists() {
        let data = sphere(n);
        if name.ends_with(".off") {
            off::write(&path, &data, &WriteOptions { ascii }).expect("write fixture");
        } else {
            ply::write(&path, &data, &WriteOptions { ascii }).expect("write fixture");
        }
    }
    path
}

/// 1M points, `float` coordinates and normals: the fixed-record fast path.
#[divan::bench(sample_count = 10)]
fn ply_read_binary_float_1m(bencher: Bencher) {
    let path = float_ply_1m();
    bencher.counter(ItemsCount::new(MILLION)).bench(|| ply::read(path).expect("read"));
}

/// 1M points as pointweave writes them (`double` coordinates and normals).
#[divan::bench(sample_count = 10)]
fn ply_read_binary_double_1m(bencher: Bencher) {
    let path = written("double-1m.ply", MILLION, false);
    bencher.counter(ItemsCount::new(MILLION)).bench(|| ply::read(&path).expect("read"));
}

/// Writing 1M points with normals as binary PLY (includes the final fsync).
#[divan::bench(sample_count = 5)]
fn ply_write_binary_1m(bencher: Bencher) {
    let data = sphere(MILLION);
    let path = dir().join("write-1m.ply");
    bencher
        .counter(ItemsCount::new(MILLION))
        .bench(|| ply::write(&path, &data, &WriteOptions::default()).expect("write"));
}

/// 100k points with normals, ascii PLY.
#[divan::bench(sample_count = 10)]
fn ply_read_ascii_100k(bencher: Bencher) {
    let path = written("ascii-100k.ply", HUNDRED_K, true);
    bencher.counter(ItemsCount::new(HUNDRED_K)).bench(|| ply::read(&path).expect("read"));
}

/// 100k points with normals, NOFF.
#[divan::bench(sample_count = 10)]
fn off_read_100k(bencher: Bencher) {
    let path = written("noff-100k.off", HUNDRED_K, false);
    bencher.counter(ItemsCount::new(HUNDRED_K)).bench(|| off::read(&path).expect("read"));
}
