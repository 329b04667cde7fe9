//! Timing driver for the peer comparison (`benches/compare_normals.py`).
//!
//! ```text
//! bench_driver knn FILE [--k 16] [--threads 2] [--runs 5] [--check 2000]
//! ```
//!
//! Reads the points of FILE (PLY through `pointweave::io::read`; if that reader is not available
//! yet, a built-in reader for binary little-endian PLY), then for each of `--runs` runs:
//!
//! * **pointweave**: `KdTree::new` (build), then `neighbourhood::compute` with
//!   `Neighbourhood::Knn { k }` (query: the k nearest of every point, the point itself excluded,
//!   into flat CSR arrays with distances);
//! * **kiddo 6**: `ImmutableKdTree::new_from_slice_parallel` (build), then for every point in
//!   parallel (rayon) `query(p).nearest_n(k + 1)` (the point itself is among the results and is
//!   dropped), written into flat `n * k` index and distance arrays (query).
//!
//! Both run inside one rayon pool of `--threads` threads. Prints one JSON object on stdout with
//! the medians over the runs (seconds) and every single run; a few checks go into the JSON too:
//! for `--check` evenly spread points the k-th neighbour distance of both libraries is compared
//! with a brute-force scan (ties make index sets ambiguous, distances are not).

use std::num::NonZero;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use pointweave::neighbourhood::{self, Neighbourhood};
use pointweave::progress::NoProgress;
use pointweave::spatial::KdTree;
use pointweave::Point3;
use rayon::prelude::*;
use serde_json::json;

/// Command-line options of the `knn` subcommand.
struct KnnOptions {
    file: String,
    k: usize,
    threads: usize,
    runs: usize,
    check: usize,
}

fn usage() -> String {
    "usage: bench_driver knn FILE [--k 16] [--threads 2] [--runs 5] [--check 2000]".to_string()
}

fn parse_args(args: &[String]) -> Result<KnnOptions, String> {
    if args.first().map(String::as_str) != Some("knn") {
        return Err(usage());
    }
    let mut opts = KnnOptions { file: String::new(), k: 16, threads: 2, runs: 5, check: 2000 };
    let mut i = 1;
    while i < args.len() {
        let a = args[i].as_str();
        let number = |name: &str| -> Result<usize, String> {
            let v = args.get(i + 1).ok_or_else(|| format!("{name} needs a value\n{}", usage()))?;
            v.parse::<usize>().map_err(|_| format!("{name}: `{v}` is not a non-negative integer"))
        };
        match a {
            "--k" | "-k" => opts.k = number(a)?,
            "--threads" | "-j" => opts.threads = number(a)?,
            "--runs" => opts.runs = number(a)?,
            "--check" => opts.check = number(a)?,
            _ if a.starts_with('-') => return Err(format!("unknown option `{a}`\n{}", usage())),
            _ if opts.file.is_empty() => {
                opts.file = a.to_string();
                i += 1;
                continue;
            }
            _ => return Err(format!("unexpected argument `{a}`\n{}", usage())),
        }
        i += 2;
    }
    if opts.file.is_empty() {
        return Err(usage());
    }
    if opts.k == 0 || opts.threads == 0 || opts.runs == 0 {
        return Err("--k, --threads and --runs must be at least 1".into());
    }
    Ok(opts)
}

/// Reads the positions of `path`: `pointweave::io::read`, or the built-in binary PLY reader when
/// that fails on a `.ply` file (e.g. while the library's PLY reader is still a stub). Returns the
/// points and the name of the reader that was used.
fn read_points(path: &Path) -> Result<(Vec<Point3>, &'static str), String> {
    match pointweave::io::read(path) {
        Ok(d) => Ok((d.cloud.positions, "pointweave::io::read")),
        Err(e) if path.extension().is_some_and(|x| x.eq_ignore_ascii_case("ply")) => {
            eprintln!("bench_driver: pointweave::io::read failed ({e}); using the built-in binary PLY reader");
            read_binary_ply(path).map(|p| (p, "bench_driver built-in binary PLY reader"))
        }
        Err(e) => Err(e.to_string()),
    }
}

/// Minimal reader for `binary_little_endian` PLY files whose first element is `vertex` with scalar
/// properties, `x y z` among them (float or double). Other elements after the vertices are ignored.
fn read_binary_ply(path: &Path) -> Result<Vec<Point3>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let bad = |msg: String| format!("{}: {msg}", path.display());
    let end = bytes.windows(11).position(|w| w == b"end_header\n").ok_or_else(|| bad("no `end_header`".into()))?;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| bad("header is not UTF-8".into()))?;
    let body = &bytes[end + 11..];
    let mut count = None;
    let mut props: Vec<(String, usize, bool)> = Vec::new(); // name, size in bytes, is a float type
    let mut in_vertex = false;
    for (line_no, line) in header.lines().enumerate() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.as_slice() {
            ["format", f, ..] if *f != "binary_little_endian" => {
                return Err(bad(format!("format `{f}` not supported by the built-in reader")))
            }
            ["element", name, n] => {
                if count.is_some() {
                    // An element after the vertices: ignored.
                    in_vertex = false;
                    continue;
                }
                in_vertex = *name == "vertex";
                if !in_vertex {
                    return Err(bad(format!("line {}: first element is `{name}`, not `vertex`", line_no + 1)));
                }
                count = Some(n.parse::<usize>().map_err(|_| bad(format!("line {}: bad count `{n}`", line_no + 1)))?);
            }
            ["property", "list", ..] if in_vertex => {
                return Err(bad(format!("line {}: list property in vertex element", line_no + 1)))
            }
            ["property", ty, name] if in_vertex => {
                let size = match *ty {
                    "char" | "uchar" | "int8" | "uint8" => 1,
                    "short" | "ushort" | "int16" | "uint16" => 2,
                    "int" | "uint" | "int32" | "uint32" | "float" | "float32" => 4,
                    "double" | "float64" => 8,
                    _ => return Err(bad(format!("line {}: unknown property type `{ty}`", line_no + 1))),
                };
                let is_float = matches!(*ty, "float" | "float32" | "double" | "float64");
                props.push((name.to_string(), size, is_float));
            }
            _ => {}
        }
    }
    let n = count.ok_or_else(|| bad("no vertex element".into()))?;
    let stride: usize = props.iter().map(|p| p.1).sum();
    let field = |name: &str| -> Result<(usize, bool), String> {
        let mut off = 0;
        for (pn, size, is_float) in &props {
            if pn == name {
                if *is_float {
                    return Ok((off, *size == 8));
                }
                return Err(bad(format!("property `{name}` is not float or double")));
            }
            off += size;
        }
        Err(bad(format!("vertex has no property `{name}`")))
    };
    let (fx, fy, fz) = (field("x")?, field("y")?, field("z")?);
    if body.len() < n * stride {
        return Err(bad(format!("{n} vertices of {stride} bytes need {} bytes, found {}", n * stride, body.len())));
    }
    let get = |rec: &[u8], (off, dbl): (usize, bool)| -> f64 {
        if dbl {
            f64::from_le_bytes(rec[off..off + 8].try_into().expect("8 bytes"))
        } else {
            f64::from(f32::from_le_bytes(rec[off..off + 4].try_into().expect("4 bytes")))
        }
    };
    Ok(body[..n * stride].chunks_exact(stride).map(|r| Point3::new(get(r, fx), get(r, fy), get(r, fz))).collect())
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    }
}

/// Timings of one run, seconds.
#[derive(Clone, Copy)]
struct Run {
    build_s: f64,
    query_s: f64,
}

fn summary(runs: &[Run]) -> serde_json::Value {
    let b: Vec<f64> = runs.iter().map(|r| r.build_s).collect();
    let q: Vec<f64> = runs.iter().map(|r| r.query_s).collect();
    let t: Vec<f64> = runs.iter().map(|r| r.build_s + r.query_s).collect();
    json!({"build_s": median(&b), "query_s": median(&q), "total_s": median(&t), "runs_build_s": b, "runs_query_s": q})
}

/// The k-th nearest distance (self excluded) of point `i` by brute force.
fn brute_kth(points: &[Point3], i: usize, k: usize) -> f64 {
    let mut d: Vec<f64> =
        points.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, q)| (*q - points[i]).length_squared()).collect();
    d.select_nth_unstable_by(k - 1, f64::total_cmp);
    d[k - 1].sqrt()
}

fn run_knn(o: &KnnOptions) -> Result<serde_json::Value, String> {
    let path = Path::new(&o.file);
    let t = Instant::now();
    let (points, reader) = read_points(path)?;
    let read_s = t.elapsed().as_secs_f64();
    let n = points.len();
    let k = o.k;
    if k >= n {
        return Err(format!("k = {k} needs at least {} points, the file has {n}", k + 1));
    }
    let arrays: Vec<[f64; 3]> = points.iter().map(|p| p.to_array()).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads)
        .build()
        .map_err(|e| format!("cannot start {} threads: {e}", o.threads))?;
    let kq = NonZero::new(k + 1).expect("k + 1 > 0");
    let mut ours = Vec::new();
    let mut theirs = Vec::new();
    let mut ours_kth = Vec::new();
    let mut kiddo_kth = Vec::new();
    let check: Vec<usize> = if o.check == 0 { Vec::new() } else { (0..n).step_by(n.div_ceil(o.check)).collect() };
    for run in 0..o.runs {
        // pointweave
        let r = pool.install(|| -> Result<Run, String> {
            let t = Instant::now();
            let tree = KdTree::new(&points).map_err(|e| e.to_string())?;
            let build_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let nb = neighbourhood::compute(&tree, Neighbourhood::Knn { k }, &NoProgress).map_err(|e| e.to_string())?;
            let query_s = t.elapsed().as_secs_f64();
            if run == 0 {
                ours_kth = check.iter().map(|&i| nb.distances_of(i)[k - 1]).collect();
            }
            Ok(Run { build_s, query_s })
        })?;
        ours.push(r);
        // kiddo 6
        let r = pool.install(|| -> Result<Run, String> {
            let t = Instant::now();
            let tree: ImmutableKdTree<f64, 3> =
                ImmutableKdTree::new_from_slice_parallel(&arrays).map_err(|e| format!("kiddo: {e:?}"))?;
            let build_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let mut indices = vec![0u32; n * k];
            let mut distances = vec![0f64; n * k];
            indices.par_chunks_mut(k).zip(distances.par_chunks_mut(k)).enumerate().with_min_len(1024).for_each(
                |(i, (idx, dist))| {
                    let res = tree.query(&arrays[i]).nearest_n::<SquaredEuclidean<f64>>(kq).execute();
                    for (m, item) in res.iter().filter(|r| r.item as usize != i).take(k).enumerate() {
                        idx[m] = item.item;
                        dist[m] = item.distance.sqrt();
                    }
                },
            );
            let query_s = t.elapsed().as_secs_f64();
            if run == 0 {
                kiddo_kth = check.iter().map(|&i| distances[i * k + k - 1]).collect();
            }
            Ok(Run { build_s, query_s })
        })?;
        theirs.push(r);
    }
    let brute: Vec<f64> = pool.install(|| check.par_iter().map(|&i| brute_kth(&points, i, k)).collect());
    let mismatch =
        |got: &[f64]| got.iter().zip(&brute).filter(|(a, b)| (*a - *b).abs() > 1e-12 * b.max(1e-300)).count();
    Ok(json!({
        "file": o.file,
        "reader": reader,
        "read_s": read_s,
        "points": n,
        "k": k,
        "threads": o.threads,
        "runs": o.runs,
        "pointweave": summary(&ours),
        "kiddo": summary(&theirs),
        "kiddo_version": "6 (ImmutableKdTree<f64, 3>, per-point nearest_n(k+1) with rayon)",
        "check": {
            "points": check.len(),
            "kth_distance_mismatch_pointweave": mismatch(&ours_kth),
            "kth_distance_mismatch_kiddo": mismatch(&kiddo_kth),
        },
    }))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = parse_args(&args).and_then(|o| run_knn(&o));
    match result {
        Ok(v) => {
            println!("{v}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("bench_driver: {e}");
            ExitCode::from(1)
        }
    }
}
