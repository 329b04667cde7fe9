//! The median of a list of lengths (the scale most stages measure gaps and steps against).

/// The upper median of `values` (the element at position `len / 2` in sorted order, by
/// `f64::total_cmp`), reordering `values` in place; `None` when empty. O(len).
pub fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    Some(*values.select_nth_unstable_by(mid, f64::total_cmp).1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upper_median_and_empty() {
        assert_eq!(median(&mut []), None);
        assert_eq!(median(&mut [3.0]), Some(3.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(3.0));
        assert_eq!(median(&mut [5.0, 1.0, 9.0]), Some(5.0));
    }
}
