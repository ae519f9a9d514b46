//! Small numeric kernels every stage uses: the median, finiteness checks.

/// The median of `v` (the upper one for an even count; 0 when empty). Reorders `v`.
pub fn median(mut v: Vec<f64>) -> f64 {
    median_in_place(&mut v)
}

/// As [`median`], on a slice it may reorder.
pub fn median_in_place(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let m = v.len() / 2;
    v.select_nth_unstable_by(m, f64::total_cmp);
    v[m]
}

/// Whether every value is finite.
#[inline]
pub fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The index of the first row with a non-finite value, if any.
pub fn first_non_finite<const N: usize>(rows: &[[f64; N]]) -> Option<usize> {
    rows.iter().position(|r| !all_finite(r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_finiteness() {
        assert_eq!(median(vec![]), 0.0);
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 3.0);
        assert!(all_finite(&[1.0, -2.0]) && !all_finite(&[1.0, f64::NAN]));
        assert_eq!(first_non_finite(&[[0.0; 3], [1.0, f64::INFINITY, 0.0]]), Some(1));
        assert_eq!(first_non_finite::<2>(&[]), None);
    }
}
