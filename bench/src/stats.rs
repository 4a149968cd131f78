//! Means and 95% confidence intervals of a handful of independent runs.

/// Two-sided 95% quantiles of Student's t for 1 to 30 degrees of freedom.
const T_975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
    2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
];

/// The 0.975 quantile of Student's t with `df` degrees of freedom (`df` >= 1;
/// beyond 30 the expansion `1.96 + 2.4 / df`, within 0.002 of the exact value).
pub fn t_975(df: usize) -> f64 {
    match df {
        0 => f64::INFINITY,
        1..=30 => T_975[df - 1],
        _ => 1.96 + 2.4 / df as f64,
    }
}

/// Mean and the half-width of its 95% confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// Sample mean.
    pub mean: f64,
    /// Half-width of the 95% interval, `t s / sqrt(n)` (infinite for one sample).
    pub half_width: f64,
    /// Number of samples.
    pub n: usize,
}

impl Estimate {
    /// The estimate from independent samples (`None` if there are none).
    pub fn of(samples: &[f64]) -> Option<Self> {
        let n = samples.len();
        if n == 0 {
            return None;
        }
        let mean = samples.iter().sum::<f64>() / n as f64;
        if n == 1 {
            return Some(Self { mean, half_width: f64::INFINITY, n });
        }
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        Some(Self { mean, half_width: t_975(n - 1) * (var / n as f64).sqrt(), n })
    }

    /// The interval's ends.
    pub fn interval(&self) -> (f64, f64) {
        (self.mean - self.half_width, self.mean + self.half_width)
    }

    /// Whether this interval lies wholly below `other`'s.
    pub fn clearly_below(&self, other: &Estimate) -> bool {
        self.interval().1 < other.interval().0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_of_known_samples() {
        // 1..=5: mean 3, s = sqrt(2.5), t(4) = 2.776.
        let e = Estimate::of(&[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        assert_eq!(e.mean, 3.0);
        assert!((e.half_width - 2.776 * (2.5f64 / 5.0).sqrt()).abs() < 1e-12);
        assert!(Estimate::of(&[]).is_none());
        assert!(Estimate::of(&[1.0]).unwrap().half_width.is_infinite());
    }

    #[test]
    fn t_quantiles_beyond_the_table_join_it() {
        // Exact: t(40) = 2.0211, t(120) = 1.9799.
        assert!((t_975(40) - 2.0211).abs() < 2e-3 && (t_975(120) - 1.9799).abs() < 2e-3);
        assert!((t_975(31) - t_975(30)).abs() < 0.01);
    }

    #[test]
    fn separated_intervals() {
        let a = Estimate { mean: 1.0, half_width: 0.1, n: 5 };
        let b = Estimate { mean: 1.5, half_width: 0.2, n: 5 };
        assert!(a.clearly_below(&b) && !b.clearly_below(&a));
        assert!(!a.clearly_below(&Estimate { mean: 1.15, half_width: 0.1, n: 5 }));
    }
}
