//! Axes: the linear map from data to pixels ([`Scale`]) and "nice" ticks in
//! 1-2-5 steps ([`nice_ticks`], [`tick_label`]).

/// A linear map from a data interval `lo..hi` onto a pixel interval
/// `px_lo..px_hi` (for a y axis `px_lo` is the bottom, the larger pixel
/// coordinate, since SVG's y grows downwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Data value at `px_lo`.
    pub lo: f64,
    /// Data value at `px_hi`.
    pub hi: f64,
    /// Pixel coordinate of `lo`.
    pub px_lo: f64,
    /// Pixel coordinate of `hi`.
    pub px_hi: f64,
}

impl Scale {
    /// The map taking `range.0 -> px.0` and `range.1 -> px.1`; the range is
    /// made usable first with [`sanitize_range`].
    pub fn new(range: (f64, f64), px: (f64, f64)) -> Self {
        let (lo, hi) = sanitize_range(range);
        Self { lo, hi, px_lo: px.0, px_hi: px.1 }
    }

    /// Pixel coordinate of the data value `v` (linear; not clamped).
    pub fn to_px(&self, v: f64) -> f64 {
        self.px_lo + (v - self.lo) / (self.hi - self.lo) * (self.px_hi - self.px_lo)
    }

    /// Data value at the pixel coordinate `px` (the inverse of [`Scale::to_px`]).
    pub fn to_data(&self, px: f64) -> f64 {
        self.lo + (px - self.px_lo) / (self.px_hi - self.px_lo) * (self.hi - self.lo)
    }
}

/// A finite, increasing, non-empty interval from what a user asked for:
/// reversed ends are swapped, a single point `v` widens to `v ± max(|v|/2, 0.5)`
/// and non-finite ends give `0..1`.
pub fn sanitize_range((a, b): (f64, f64)) -> (f64, f64) {
    if !a.is_finite() || !b.is_finite() {
        return (0.0, 1.0);
    }
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    // A span lost to rounding counts as a point, too.
    if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) || hi == lo {
        let half = (0.5 * lo.abs()).max(0.5);
        return (lo - half, hi + half);
    }
    (lo, hi)
}

/// The tick step for `lo..hi`: the smallest 1, 2 or 5 times a power of ten
/// giving at most `max_ticks` ticks inside the range, or the largest giving
/// at least two ticks if that step leaves fewer (`-40..40` with at most
/// four ticks gets step 20, five ticks, rather than the single tick 0).
pub fn tick_step(lo: f64, hi: f64, max_ticks: usize) -> f64 {
    let (mantissa, exponent) = tick_step_parts(lo, hi, max_ticks);
    step_value(mantissa, exponent)
}

/// [`tick_step`] as `(mantissa, exponent)`, the step being
/// `mantissa * 10^exponent` with the mantissa 1, 2 or 5.
fn tick_step_parts(lo: f64, hi: f64, max_ticks: usize) -> (f64, i32) {
    let (lo, hi) = sanitize_range((lo, hi));
    let max_ticks = max_ticks.max(2) as f64;
    let mut exponent = ((hi - lo) / max_ticks).log10().floor() as i32 - 1;
    let mut finer = (1.0, exponent);
    loop {
        for mantissa in [1.0, 2.0, 5.0] {
            let count = tick_count(lo, hi, step_value(mantissa, exponent));
            if count as f64 <= max_ticks {
                // Two ticks at least, even if that takes one more than asked.
                return if count < 2 { finer } else { (mantissa, exponent) };
            }
            finer = (mantissa, exponent);
        }
        exponent += 1;
    }
}

/// `multiple * 10^exponent`, dividing for negative exponents so that
/// `3 * 0.2` comes out as the double nearest 0.6.
fn step_value(multiple: f64, exponent: i32) -> f64 {
    if exponent < 0 { multiple / 10f64.powi(-exponent) } else { multiple * 10f64.powi(exponent) }
}

/// Number of multiples of `step` in `lo..=hi` (with a relative tolerance,
/// so that range ends which are multiples count despite rounding).
fn tick_count(lo: f64, hi: f64, step: f64) -> i64 {
    let (first, last) = tick_index_range(lo, hi, step);
    (last - first + 1).max(0)
}

/// Indices `k` of the first and last multiples `k * step` in `lo..=hi`.
fn tick_index_range(lo: f64, hi: f64, step: f64) -> (i64, i64) {
    let eps = 1e-9;
    ((lo / step - eps).ceil() as i64, (hi / step + eps).floor() as i64)
}

/// Ticks for `lo..hi`: the multiples of [`tick_step`] inside the range
/// (computed from the integer multiple, so they carry no accumulated
/// rounding and are the doubles nearest the decimal values).
pub fn nice_ticks(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    let (lo, hi) = sanitize_range((lo, hi));
    let (mantissa, exponent) = tick_step_parts(lo, hi, max_ticks);
    let (first, last) = tick_index_range(lo, hi, step_value(mantissa, exponent));
    (first..=last).map(|k| step_value(k as f64 * mantissa, exponent)).collect()
}

/// The label of the tick `v` on an axis of tick step `step`: as many
/// decimals as the step needs (`0.25` is not a step, `0.2` and `0.05` are),
/// in exponent form (`2e-6`, `1.5e7`) when the step is below 1e-4 or at
/// least 1e6; never `-0`.
pub fn tick_label(v: f64, step: f64) -> String {
    let step = step.abs();
    if !v.is_finite() || !step.is_finite() || step == 0.0 {
        return format!("{v}");
    }
    let v = if v.abs() < 1e-9 * step { 0.0 } else { v };
    let step_exp = step.log10().floor() as i32;
    if !(-4..6).contains(&step_exp) {
        if v == 0.0 {
            return "0".into();
        }
        let digits = (v.abs().log10().floor() as i32 - step_exp).max(0) as usize;
        return trim_exponent(&format!("{v:.digits$e}"));
    }
    let decimals = (-step_exp).max(0) as usize;
    let label = format!("{v:.decimals$}");
    if label.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        return label.trim_start_matches('-').into();
    }
    label
}

/// How an axis reads its data values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AxisKind {
    /// The values themselves: 1-2-5 ticks.
    #[default]
    Linear,
    /// Common logarithms of the quantity shown (the caller passes `log10 v`):
    /// ticks at whole decades, labelled with the quantity (`1e-9`, `1`, `100`).
    Decades,
}

/// The ticks on `lo..hi` of an axis of this kind and their step (at most
/// `max_ticks`, except that a decade axis always shows at least its two
/// ends' decades when they fall inside).
pub fn axis_ticks(kind: AxisKind, lo: f64, hi: f64, max_ticks: usize) -> (Vec<f64>, f64) {
    match kind {
        AxisKind::Linear => (nice_ticks(lo, hi, max_ticks), tick_step(lo, hi, max_ticks)),
        AxisKind::Decades => {
            let (lo, hi) = sanitize_range((lo, hi));
            let (first, last) = (lo.ceil() as i64, hi.floor() as i64);
            let count = (last - first + 1).max(1) as usize;
            let stride = count.div_ceil(max_ticks.max(1)).max(1);
            let ticks = (first..=last).step_by(stride).map(|k| k as f64).collect();
            (ticks, stride as f64)
        }
    }
}

/// The label of tick `v` on an axis of this kind and tick step `step`.
pub fn axis_label(kind: AxisKind, v: f64, step: f64) -> String {
    match kind {
        AxisKind::Linear => tick_label(v, step),
        AxisKind::Decades => match v.round() as i32 {
            k @ 0..=3 => format!("{}", 10i64.pow(k as u32)),
            k => format!("1e{k}"),
        },
    }
}

/// `"1.50e-6"` stays; `"2e0"` becomes `"2"`.
fn trim_exponent(s: &str) -> String {
    s.strip_suffix("e0").unwrap_or(s).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_nice(step: f64) -> bool {
        let m = step / 10f64.powf(step.log10().floor());
        [1.0, 2.0, 5.0].iter().any(|n| (m - n).abs() < 1e-9)
    }

    #[test]
    fn plot_ticks_are_nice_and_inside_the_range() {
        for &(lo, hi, n) in &[
            (0.0, 1.0, 6),
            (-250.0, 0.0, 6),
            (-0.3, 0.14, 8),
            (1e-7, 3.3e-7, 5),
            (-3.0, 17.0, 10),
            (0.0, 5.0, 11),
            (123456.0, 123789.0, 4),
            (-40.0, 40.0, 4),
        ] {
            let ticks = nice_ticks(lo, hi, n);
            let step = tick_step(lo, hi, n);
            assert!(is_nice(step), "{lo}..{hi}: step {step}");
            assert!(ticks.len() >= 2, "{lo}..{hi}: {ticks:?}");
            let coarser_leaves_one = ticks.len() > n;
            for w in ticks.windows(2) {
                assert!(((w[1] - w[0]) / step - 1.0).abs() < 1e-9);
            }
            let tol = 1e-9 * step;
            assert!(ticks.iter().all(|&t| t >= lo - tol && t <= hi + tol), "{ticks:?}");
            // The step is the smallest nice one: halving it (to the next nice
            // step down) would exceed n.
            let finer = [0.5, 0.5, 0.4][[1.0, 2.0, 5.0]
                .iter()
                .position(|m| (step / 10f64.powf(step.log10().floor()) - m).abs() < 1e-9)
                .unwrap_or(0)]
                * step;
            if coarser_leaves_one {
                assert_eq!(step, 20.0, "{lo}..{hi}");
            } else {
                assert!(nice_ticks_count(lo, hi, finer) > n, "{lo}..{hi}: {finer} also fits");
            }
        }
        assert_eq!(nice_ticks(-40.0, 40.0, 4), [-40.0, -20.0, 0.0, 20.0, 40.0]);
        assert_eq!(nice_ticks(0.0, 1.0, 6), [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(nice_ticks(-250.0, 0.0, 6), [-250.0, -200.0, -150.0, -100.0, -50.0, 0.0]);
        assert_eq!(nice_ticks(0.0, 5.0, 11), [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0]);
    }

    fn nice_ticks_count(lo: f64, hi: f64, step: f64) -> usize {
        tick_count(lo, hi, step) as usize
    }

    #[test]
    fn plot_ticks_survive_bad_ranges() {
        assert_eq!(nice_ticks(1.0, 0.0, 6), nice_ticks(0.0, 1.0, 6));
        assert!(nice_ticks(f64::NAN, 1.0, 6).len() >= 2);
        let point = nice_ticks(3.0, 3.0, 6);
        assert!(point.len() >= 2 && point.contains(&3.0), "{point:?}");
        assert_eq!(sanitize_range((0.0, 0.0)), (-0.5, 0.5));
    }

    #[test]
    fn plot_tick_labels() {
        assert_eq!(tick_label(0.2, 0.2), "0.2");
        assert_eq!(tick_label(-0.05, 0.05), "-0.05");
        assert_eq!(tick_label(100.0, 50.0), "100");
        assert_eq!(tick_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(tick_label(-1e-17, 0.1), "0.0");
        assert_eq!(tick_label(2e-6, 1e-6), "2e-6");
        assert_eq!(tick_label(1.5e-6, 5e-7), "1.5e-6");
        assert_eq!(tick_label(3e7, 1e7), "3e7");
    }

    #[test]
    fn plot_data_to_pixel_mapping() {
        // x: data 0..10 onto pixels 100..500.
        let x = Scale::new((0.0, 10.0), (100.0, 500.0));
        assert_eq!(x.to_px(0.0), 100.0);
        assert_eq!(x.to_px(10.0), 500.0);
        assert_eq!(x.to_px(2.5), 200.0);
        assert_eq!(x.to_px(-2.5), 0.0);
        // y: data -1..1 onto pixels 400 (bottom) .. 50 (top).
        let y = Scale::new((-1.0, 1.0), (400.0, 50.0));
        assert_eq!(y.to_px(-1.0), 400.0);
        assert_eq!(y.to_px(1.0), 50.0);
        assert_eq!(y.to_px(0.0), 225.0);
        for v in [-1.0, -0.3, 0.0, 0.7, 3.0] {
            assert!((y.to_data(y.to_px(v)) - v).abs() < 1e-12);
        }
    }
}
