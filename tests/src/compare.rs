//! How far one array of results is from another: the measure the tests put their
//! tolerances on when two implementations of one function are compared.

/// The largest |got − want| over the entries, relative to the largest |want| (an array of
/// zeros counts as scale 1e-300, so that any difference from it is large), and the entry
/// where it is.
///
/// # Panics
/// If the arrays' lengths differ: the two do not compute the same outputs.
#[must_use]
pub fn relative_difference(got: &[f64], want: &[f64]) -> (f64, usize) {
    assert_eq!(got.len(), want.len(), "the arrays' lengths");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs() / scale)
        .enumerate()
        .fold((0.0, 0), |(m, at), (e, d)| {
            // NaN is never ≤ m: it is kept, so that a tolerance check fails on it.
            if d > m || d.is_nan() { (d, e) } else { (m, at) }
        })
}

#[cfg(test)]
mod tests {
    use super::relative_difference;

    #[test]
    fn the_largest_entry_sets_the_scale_and_nan_is_kept() {
        assert_eq!(relative_difference(&[1.0, 4.5], &[1.0, 4.0]), (0.125, 1));
        assert_eq!(relative_difference(&[0.0, 0.0], &[0.0, 0.0]), (0.0, 0));
        let (d, at) = relative_difference(&[f64::NAN, 1.0], &[1.0, 2.0]);
        assert!(d.is_nan() && at == 0);
    }
}
