//! Reading a light schedule: colour at an instant, and the lit and dark pieces of an interval.

use crate::model::Rgb;

/// A light key `(t, colour)`: the colour from `t` until the next key. Keys are sorted with
/// strictly increasing times; before the first key the drone is dark.
pub(crate) type Key = (f64, Rgb);

/// Colour at `t`, where a key up to `eps` after `t` already counts (times in files are rounded
/// to 1 µs).
pub(crate) fn color_at(keys: &[Key], t: f64, eps: f64) -> Rgb {
    let i = keys.partition_point(|k| k.0 <= t + eps);
    if i == 0 { Rgb::BLACK } else { keys[i - 1].1 }
}

/// Calls `f(start, end, colour)` for the constant-colour pieces of `[a, b]`, in order.
pub(crate) fn for_each_piece(keys: &[Key], a: f64, b: f64, mut f: impl FnMut(f64, f64, Rgb)) {
    if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) {
        return;
    }
    let mut i = keys.partition_point(|k| k.0 <= a);
    let mut color = if i == 0 { Rgb::BLACK } else { keys[i - 1].1 };
    let mut cur = a;
    loop {
        let next = keys.get(i).map_or(b, |k| k.0.min(b));
        if next > cur {
            f(cur, next, color);
        }
        match keys.get(i) {
            Some(k) if k.0 < b => {
                color = k.1;
                cur = k.0;
                i += 1;
            }
            _ => break,
        }
    }
}

/// Seconds of `[a, b]` during which the drone is lit (any colour but black).
pub(crate) fn lit_seconds(keys: &[Key], a: f64, b: f64) -> f64 {
    let mut total = 0.0;
    for_each_piece(keys, a, b, |s, e, c| {
        if !c.is_dark() {
            total += e - s;
        }
    });
    total
}

/// The lit pieces of `[a, b]` longer than `eps`.
pub(crate) fn lit_pieces(keys: &[Key], a: f64, b: f64, eps: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for_each_piece(keys, a, b, |s, e, c| {
        if !c.is_dark() {
            match out.last_mut() {
                Some(last) if last.1 >= s => last.1 = e,
                _ => out.push((s, e)),
            }
        }
    });
    out.retain(|&(s, e)| e - s > eps);
    out
}

/// Start of the first dark piece of `[a, b]` longer than `eps`, if any.
pub(crate) fn first_dark(keys: &[Key], a: f64, b: f64, eps: f64) -> Option<f64> {
    let mut found = None;
    let mut run: Option<(f64, f64)> = None;
    for_each_piece(keys, a, b, |s, e, c| {
        if found.is_some() {
            return;
        }
        if c.is_dark() {
            let r = run.get_or_insert((s, e));
            r.1 = e;
            if r.1 - r.0 > eps {
                found = Some(r.0);
            }
        } else {
            run = None;
        }
    });
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    const RED: Rgb = Rgb::new(255, 0, 0);

    #[test]
    fn reads_colour_pieces_and_dark_gaps() {
        let keys = [(1.0, RED), (1.06, Rgb::BLACK), (2.0, Rgb::WHITE)];
        assert_eq!(color_at(&keys, 0.5, 1e-6), Rgb::BLACK);
        assert_eq!(color_at(&keys, 1.0 - 1e-7, 1e-6), RED);
        assert_eq!(color_at(&keys, 1.5, 1e-6), Rgb::BLACK);
        assert!((lit_seconds(&keys, 1.0, 1.1) - 0.06).abs() < 1e-12);
        assert!((lit_seconds(&keys, 0.0, 3.0) - 1.06).abs() < 1e-12);
        assert_eq!(
            lit_pieces(&keys, 0.0, 3.0, 1e-6),
            vec![(1.0, 1.06), (2.0, 3.0)]
        );
        assert_eq!(first_dark(&keys, 1.0, 1.5, 1e-6), Some(1.06));
        assert_eq!(first_dark(&keys, 2.0, 2.5, 1e-6), None);
        assert_eq!(first_dark(&[], 2.0, 2.5, 1e-6), Some(2.0));
        assert!(lit_pieces(&keys, 3.0, 3.0, 0.0).is_empty());
    }

    #[test]
    fn adjacent_lit_pieces_join() {
        let keys = [(0.0, RED), (0.5, Rgb::WHITE)];
        assert_eq!(lit_pieces(&keys, 0.0, 1.0, 1e-6), vec![(0.0, 1.0)]);
    }
}
