//! Shared harness of the fuzz targets (fuzz/README.md): the readers are fed arbitrary bytes
//! through a real file (the path every command takes), the geometric stages arbitrary small
//! clouds; whatever comes back must be valid.

use std::io::Write;
use std::path::PathBuf;

use pointweave::io::{read, Dataset};
use pointweave::Point3;

/// Writes `data` to a per-process scratch file with the extension `ext` and reads it with
/// [`pointweave::io::read`]; an `Ok` result must pass [`Dataset::validate`], and an error must
/// name the file.
pub fn read_as(ext: &str, data: &[u8]) {
    let dir = std::env::var_os("POINTWEAVE_FUZZ_DIR").map(PathBuf::from).unwrap_or_else(std::env::temp_dir);
    let path = dir.join(format!("pointweave-fuzz-{}.{ext}", std::process::id()));
    {
        let mut f = std::fs::File::create(&path).expect("scratch file");
        f.write_all(data).expect("scratch write");
    }
    // The LAS/LAZ reader runs the third-party decoder under catch_unwind and reports its panics
    // as errors (io::las::read); libFuzzer's panic hook would abort on those caught panics, so it
    // is silenced for the call. A panic that escapes the reader still aborts the target.
    let caught = matches!(ext, "las" | "laz");
    let hook = caught.then(|| {
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        hook
    });
    let result = read(&path);
    if let Some(hook) = hook {
        std::panic::set_hook(hook);
    }
    match result {
        Ok(d) => check(&d),
        Err(e) => {
            let message = e.to_string();
            assert!(message.contains(&*path.to_string_lossy()), "error does not name the file: {message}");
        }
    }
}

fn check(d: &Dataset) {
    if let Err(e) = d.validate() {
        panic!("reader returned an invalid dataset: {e}");
    }
}

/// Up to `max` points from `data` (`pointweave_testkit::shapes::points_from_f32_le`, the
/// encoding the regression tests decode too).
pub fn points(data: &[u8], max: usize) -> Vec<Point3> {
    pointweave_testkit::shapes::points_from_f32_le(data, max)
}
