//! Band-limited white noise on the measurement (DESIGN.md, Noise): the
//! common simulation block's definition. A noise power `P` (the height of the
//! power spectral density) and a sample time `Ts` give independent Gaussian
//! samples of variance `P / Ts`, each held for `Ts`.
//!
//! Reproducible by construction: sample `j` of channel `c` is a pure function
//! of `(seed, c, j)`. The generator is ChaCha8 keyed by the seed, with the
//! channel as its stream and the sample number as its position, so a
//! lockstep run gives the same noise whatever the timing, and any sample can
//! be recomputed on its own.

use bus::message::{OwnedState, StateSample};
use bus::os::monotonic_ns;
use bus::relay::Hop;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// One noise definition: power and sample time.
#[derive(Debug, Clone, PartialEq)]
pub struct BandLimitedNoise {
    seed: u64,
    /// Standard deviation `sqrt(P / Ts)`.
    sigma: f64,
    sample_time_ns: u64,
}

impl BandLimitedNoise {
    /// Noise of power `power` (>= 0) held for `sample_time_ns` (> 0).
    pub fn new(power: f64, sample_time_ns: u64, seed: u64) -> Self {
        Self { seed, sigma: (power / (sample_time_ns as f64 * 1e-9)).sqrt(), sample_time_ns }
    }

    /// The standard deviation of one sample, `sqrt(P / Ts)`.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The noise of `channel` at simulated time `sim_time_ns`.
    pub fn at(&self, channel: u64, sim_time_ns: u64) -> f64 {
        self.in_interval(channel, sim_time_ns / self.sample_time_ns)
    }

    /// The noise of `channel` over hold interval `j` (simulated times
    /// `j Ts` up to `(j + 1) Ts`).
    pub fn in_interval(&self, channel: u64, j: u64) -> f64 {
        self.sigma * standard_normal(self.seed, channel, j)
    }
}

/// Sample `index` of a standard normal stream: Box-Muller on two 53-bit
/// uniforms, which always takes four 32-bit words, so the position of sample
/// `index` is `4 * index`.
pub fn standard_normal(seed: u64, channel: u64, index: u64) -> f64 {
    let mut rng = ChaCha8Rng::from_seed(key(seed));
    rng.set_stream(channel);
    rng.set_word_pos(4 * u128::from(index));
    let u1 = ((rng.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64); // (0, 1]
    let u2 = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64); // [0, 1)
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A 256-bit ChaCha key from a 64-bit seed (SplitMix64, so nearby seeds give
/// unrelated keys).
fn key(seed: u64) -> [u8; 32] {
    let mut state = seed;
    let mut out = [0u8; 32];
    for chunk in out.chunks_exact_mut(8) {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        chunk.copy_from_slice(&(z ^ (z >> 31)).to_le_bytes());
    }
    out
}

/// The noise-proc step: the sensor sample of a measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseInjector {
    position: Option<BandLimitedNoise>,
    velocity: Option<BandLimitedNoise>,
}

impl NoiseInjector {
    /// Position noise of power `position_power` and velocity noise of power
    /// `velocity_power`, both held for `sample_time_ns`. Power 0 leaves that
    /// channel untouched (bit for bit).
    pub fn new(position_power: f64, velocity_power: f64, sample_time_ns: u64, seed: u64) -> Self {
        let make = |p: f64| (p > 0.0).then(|| BandLimitedNoise::new(p, sample_time_ns, seed));
        Self { position: make(position_power), velocity: make(velocity_power) }
    }

    /// The measurement with noise added into `sensor` (its buffer reused),
    /// each coordinate on its own channels ([`position_channel`],
    /// [`velocity_channel`]).
    pub fn apply(&self, measurement: &StateSample<'_>, sensor: &mut OwnedState) {
        sensor.copy_from(measurement);
        let n = measurement.positions().len();
        let t = measurement.sim_time_ns;
        let (q, qd) = sensor.values.split_at_mut(n);
        if let Some(noise) = &self.position {
            for (i, v) in q.iter_mut().enumerate() {
                *v += noise.at(position_channel(i), t);
            }
        }
        if let Some(noise) = &self.velocity {
            for (i, v) in qd.iter_mut().take(n).enumerate() {
                *v += noise.at(velocity_channel(i), t);
            }
        }
    }
}

/// The noise of the next hold intervals, drawn before their samples come:
/// noise-proc draws it while the rest of the loop runs, so a sample only
/// has it added. The noise is a pure function of (seed, channel, interval),
/// so drawing it early changes no value ([`NoiseInjector::apply_drawn`]
/// adds the very numbers [`NoiseInjector::apply`] would draw).
#[derive(Debug, Clone, Default)]
pub struct Drawn {
    /// Two hold intervals' noise: positions then velocities, 2n values.
    slots: [(Option<u64>, Vec<f64>); 2],
}

impl NoiseInjector {
    /// The hold interval of simulated time `t` (`None`: no noise at all).
    fn interval(&self, t: u64) -> Option<u64> {
        self.position.as_ref().or(self.velocity.as_ref()).map(|noise| t / noise.sample_time_ns)
    }

    /// Draws the noise of interval `j` of `n` coordinates into `values`.
    fn draw(&self, j: u64, n: usize, values: &mut Vec<f64>) {
        values.clear();
        for (noise, channel) in
            [(&self.position, position_channel as fn(usize) -> u64), (&self.velocity, velocity_channel)]
        {
            let draw = |i| noise.as_ref().map_or(0.0, |noise| noise.in_interval(channel(i), j));
            values.extend((0..n).map(draw));
        }
    }

    /// Makes `drawn` hold the noise of the interval of simulated time `t`
    /// and of the one after, for `n` coordinates (what the next sample
    /// needs, whether it is held or new); draws only what it lacks.
    pub fn draw_ahead(&self, t: u64, n: usize, drawn: &mut Drawn) {
        let Some(j) = self.interval(t) else { return };
        for want in [j, j + 1] {
            if drawn.slots.iter().any(|(k, v)| *k == Some(want) && v.len() == 2 * n) {
                continue;
            }
            let stale = drawn.slots.iter().position(|(k, _)| *k != Some(j) && *k != Some(j + 1)).unwrap_or(0);
            let (k, values) = &mut drawn.slots[stale];
            self.draw(want, n, values);
            *k = Some(want);
        }
    }

    /// [`Self::apply`] with the noise taken from `drawn` when it holds the
    /// sample's interval (else drawn now, as `apply` does).
    pub fn apply_drawn(&self, measurement: &StateSample<'_>, sensor: &mut OwnedState, drawn: &Drawn) {
        let n = measurement.positions().len();
        let j = self.interval(measurement.sim_time_ns);
        let Some((_, values)) = drawn.slots.iter().find(|(k, v)| k.is_some() && *k == j && v.len() == 2 * n) else {
            return self.apply(measurement, sensor);
        };
        sensor.copy_from(measurement);
        let (q, qd) = sensor.values.split_at_mut(n);
        let (noise_q, noise_qd) = values.split_at(n);
        if self.position.is_some() {
            q.iter_mut().zip(noise_q).for_each(|(v, w)| *v += w);
        }
        if self.velocity.is_some() {
            qd.iter_mut().zip(noise_qd).for_each(|(v, w)| *v += w);
        }
    }
}

/// noise-proc's hop: each measurement gets the noise drawn ahead for it,
/// is stamped and goes out; then the noise of the next sample is drawn.
#[derive(Debug, Clone)]
pub struct Injecting {
    noise: NoiseInjector,
    drawn: Drawn,
    /// The last measurement's simulated time and coordinates.
    last: Option<(u64, usize)>,
}

impl Injecting {
    /// The hop of `noise`.
    pub fn new(noise: NoiseInjector) -> Self {
        Self { noise, drawn: Drawn::default(), last: None }
    }
}

impl Hop<bus::message::StateHeader> for Injecting {
    fn step(&mut self, measurement: &StateSample<'_>, sensor: &mut OwnedState) -> bool {
        self.noise.apply_drawn(measurement, sensor, &self.drawn);
        sensor.stamps.noise_publish_ns = monotonic_ns();
        self.last = Some((measurement.sim_time_ns, measurement.positions().len()));
        true
    }

    fn ahead(&mut self) {
        if let Some((t, n)) = self.last {
            self.noise.draw_ahead(t, n, &mut self.drawn);
        }
    }
}

/// The coordinates whose channels keep the numbering of the 8-coordinate
/// bus (positions on 0-7, velocities on 8-15), so that seeded runs of the
/// small plants reproduce across versions.
const FIRST_CHANNELS: usize = 8;

/// The noise channel of position `i`: `i` for the first eight, `2^32 + i`
/// beyond.
pub fn position_channel(i: usize) -> u64 {
    if i < FIRST_CHANNELS { i as u64 } else { (1 << 32) + i as u64 }
}

/// The noise channel of velocity `i`: `8 + i` for the first eight,
/// `2^33 + i` beyond (never a position's).
pub fn velocity_channel(i: usize) -> u64 {
    if i < FIRST_CHANNELS { (FIRST_CHANNELS + i) as u64 } else { (1 << 33) + i as u64 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_coordinate_has_channels_of_its_own_and_the_first_eight_keep_theirs() {
        let n = 4096;
        let mut all: Vec<u64> = (0..n).map(position_channel).chain((0..n).map(velocity_channel)).collect();
        assert_eq!((position_channel(7), velocity_channel(0), velocity_channel(7)), (7, 8, 15));
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), 2 * n, "no two channels alike");
    }

    fn moments(xs: &[f64]) -> (f64, f64) {
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (xs.len() - 1) as f64;
        (mean, var)
    }

    /// Variance P / Ts: with 2e5 samples the standard error of the variance
    /// is sqrt(2 / 2e5) = 0.3%, so 2% is a six-sigma band; the mean is within
    /// six standard errors of 0.
    #[test]
    fn samples_have_variance_power_over_sample_time() {
        let noise = BandLimitedNoise::new(1e-6, 1_000_000, 7);
        let xs: Vec<f64> = (0..200_000u64).map(|j| noise.at(0, j * 1_000_000)).collect();
        let (mean, var) = moments(&xs);
        assert!((var / 1e-3 - 1.0).abs() < 0.02, "variance {var}");
        assert!(mean.abs() < 6.0 * (1e-3f64 / 2e5).sqrt(), "mean {mean}");
        // Fourth moment of a normal: 3 sigma^4 (Box-Muller, not a uniform).
        let kurtosis = xs.iter().map(|x| x.powi(4)).sum::<f64>() / xs.len() as f64 / (var * var);
        assert!((kurtosis - 3.0).abs() < 0.1, "kurtosis {kurtosis}");
    }

    /// Held for Ts; successive samples and distinct channels uncorrelated.
    #[test]
    fn samples_are_held_and_independent() {
        let noise = BandLimitedNoise::new(1.0, 10_000_000, 3);
        assert_eq!(noise.at(0, 0), noise.at(0, 9_999_999));
        assert_ne!(noise.at(0, 0), noise.at(0, 10_000_000));
        let n = 50_000u64;
        let a: Vec<f64> = (0..n).map(|j| standard_normal(3, 0, j)).collect();
        let b: Vec<f64> = (0..n).map(|j| standard_normal(3, 1, j)).collect();
        let lag: f64 = a.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / n as f64;
        let cross: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>() / n as f64;
        let bound = 6.0 / (n as f64).sqrt();
        assert!(lag.abs() < bound && cross.abs() < bound, "lag {lag}, cross {cross}");
    }

    /// The held process as a tick-rate controller reads it (Ts = 4 ticks):
    /// its autocorrelation is the triangle `1 - lag / Ts` below one sample
    /// time and zero from one sample time on. With n = 4e5 ticks (1e5
    /// independent samples) the standard error of a zero correlation is
    /// about sqrt(Ts_ticks / n) = 0.3%; each lag is held to five of them,
    /// and the Ljung-Box statistic over the 20 lags Ts, 2 Ts, ... to the
    /// 0.9999 quantile of chi-squared with 20 degrees of freedom (51.2).
    #[test]
    fn autocorrelation_is_a_triangle_of_one_sample_time() {
        let (ts_ticks, tick_ns, n) = (4u64, 1_000_000u64, 400_000u64);
        let noise = BandLimitedNoise::new(2e-6, ts_ticks * tick_ns, 11);
        let xs: Vec<f64> = (0..n).map(|k| noise.at(0, k * tick_ns)).collect();
        let (mean, var) = moments(&xs);
        assert!((var / (2e-6 / 4e-3) - 1.0).abs() < 0.03, "variance {var}, expected P / Ts = 5e-4");
        let r = |lag: usize| {
            let c: f64 = xs.iter().zip(&xs[lag..]).map(|(a, b)| (a - mean) * (b - mean)).sum();
            c / (xs.len() - lag) as f64 / var
        };
        let standard_error = (ts_ticks as f64 / n as f64).sqrt();
        for lag in 1..ts_ticks as usize {
            let expected = 1.0 - lag as f64 / ts_ticks as f64;
            assert!((r(lag) - expected).abs() < 5.0 * standard_error, "lag {lag}: {} vs {expected}", r(lag));
        }
        let mut ljung_box = 0.0;
        for lag in (ts_ticks as usize..).step_by(ts_ticks as usize).take(20) {
            assert!(r(lag).abs() < 5.0 * standard_error, "lag {lag} ticks: r = {}", r(lag));
            // On the independent samples: lag j = lag / Ts of N = n / Ts samples.
            let (samples, j) = ((n / ts_ticks) as f64, (lag as u64 / ts_ticks) as f64);
            ljung_box += samples * (samples + 2.0) * r(lag).powi(2) / (samples - j);
        }
        assert!(ljung_box < 51.2, "Ljung-Box Q = {ljung_box} over 20 lags");
    }

    #[test]
    fn same_seed_same_noise_other_seed_other_noise() {
        assert_eq!(standard_normal(1, 2, 3), standard_normal(1, 2, 3));
        assert_ne!(standard_normal(1, 2, 3), standard_normal(2, 2, 3));
    }

    /// The noise drawn ahead is the noise drawn on the spot, bit for bit,
    /// whether the next sample is new, held (Ts of 3 ticks), skips an
    /// interval or goes back, and with one of the two noises off.
    #[test]
    fn noise_drawn_ahead_is_the_noise_drawn_on_the_spot() {
        for (position, velocity) in [(1e-6, 2e-6), (1e-6, 0.0), (0.0, 2e-6)] {
            let noise = NoiseInjector::new(position, velocity, 3_000_000, 5);
            let mut drawn = Drawn::default();
            let (mut ahead, mut spot) = (OwnedState::default(), OwnedState::default());
            for (k, tick) in [0u64, 1, 2, 3, 4, 9, 10, 2, 11].into_iter().enumerate() {
                let m = OwnedState::new(k as u64, tick * 1_000_000, &[0.1, -0.0, 3.0], &[1.0, -0.0, 2.0]);
                noise.apply_drawn(&m.view(), &mut ahead, &drawn);
                noise.apply(&m.view(), &mut spot);
                assert_eq!(
                    ahead.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    spot.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    "tick {tick}"
                );
                assert_eq!(ahead, spot);
                noise.draw_ahead(m.header.sim_time_ns, 3, &mut drawn);
            }
        }
    }

    #[test]
    fn zero_power_passes_the_sample_through() {
        let m = OwnedState::new(5, 5_000_000, &[0.1, -0.0], &[1.0, 2.0]);
        let mut sensor = OwnedState::default();
        NoiseInjector::new(0.0, 0.0, 1_000_000, 1).apply(&m.view(), &mut sensor);
        assert_eq!(sensor, m);
        NoiseInjector::new(1e-6, 0.0, 1_000_000, 1).apply(&m.view(), &mut sensor);
        let (noisy, m) = (sensor.view(), m.view());
        assert!(noisy.positions().iter().zip(m.positions()).all(|(a, b)| a != b));
        assert_eq!((noisy.velocities(), noisy.header), (m.velocities(), m.header));
    }
}
