//! Text output formatted in parallel: the items of a long list (vertex lines, face lines, the
//! indices of a long polyline) are formatted by all threads into per-chunk buffers, which are
//! written in order. The bytes are exactly those of formatting the items one after another, so
//! the output does not depend on the number of threads. Memory stays bounded: one round of
//! chunks is in flight at a time.

use std::io::Write;

use rayon::prelude::*;

/// Items per chunk.
const CHUNK: usize = 16_384;
/// Chunks formatted per round (then written before the next round starts).
const ROUND: usize = 16;

/// Writes `item(0), item(1), …, item(count − 1)` to `w`, where `item(i, buf)` appends the bytes
/// of item `i` to `buf` (writing into a `Vec<u8>` cannot fail).
///
/// # Errors
/// The first error of writing to `w`.
pub fn write_items<W, F>(w: &mut W, count: usize, item: F) -> std::io::Result<()>
where
    W: Write,
    F: Fn(usize, &mut Vec<u8>) + Sync,
{
    let chunks = count.div_ceil(CHUNK);
    for round in (0..chunks).step_by(ROUND) {
        let buffers: Vec<Vec<u8>> = (round..(round + ROUND).min(chunks))
            .into_par_iter()
            .map(|c| {
                let mut buf = Vec::with_capacity(CHUNK * 32);
                for i in c * CHUNK..((c + 1) * CHUNK).min(count) {
                    item(i, &mut buf);
                }
                buf
            })
            .collect();
        for buf in &buffers {
            w.write_all(buf)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_bytes_as_sequential_formatting() {
        let n = 3 * CHUNK * ROUND / 2 + 17;
        let format = |i: usize, buf: &mut Vec<u8>| {
            let _ = writeln!(buf, "v {} {}", i, (i as f64).sqrt());
        };
        let mut expected = Vec::new();
        for i in 0..n {
            format(i, &mut expected);
        }
        let mut got = Vec::new();
        write_items(&mut got, n, format).unwrap();
        assert_eq!(got, expected);
        let mut empty = Vec::new();
        write_items(&mut empty, 0, format).unwrap();
        assert!(empty.is_empty());
    }
}
