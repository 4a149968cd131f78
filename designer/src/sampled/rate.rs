//! How slowly a controller file's loop can be sampled: the lowest rate at
//! which the sampled loop is still stable, scanning down from a rate that
//! is stable, or the rate from which it is stable, scanning up from one that
//! is not.
//!
//! A PDP law's delay must stay a whole number of ticks, so its rates are
//! `N / τ` for whole N (the scan visits every N); an LQR law's rate is any
//! positive number (a geometric scan, then bisection to 1e-4 relative). A
//! Kalman filter is designed for one rate and has no such search.
//! Stability need not be monotone in the rate: the answer is the end of the
//! run of stable rates that contains the starting one (or, scanning up, the
//! first stable rate found).

use models::LinearPlant;
use wire::ControllerFile;

use super::{DigitalController, SampledError, SampledLoop, VelocitySource};

/// The work a search may do: the sum over its rates of the loop's states
/// cubed (the eigenvalue problem's cost), about 20 s here.
pub const SEARCH_BUDGET: f64 = 3e10;

/// What a rate search found.
#[derive(Debug, Clone, PartialEq)]
pub struct RateBound {
    /// The lowest (scanning down) or first (scanning up) stable rate, Hz.
    pub stable_hz: f64,
    /// The unstable rate next to it, Hz, if one was found.
    pub unstable_hz: Option<f64>,
    /// Loops whose spectral radius was computed.
    pub evaluations: usize,
}

/// Why no rate bound was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RateError {
    /// The loop of some rate could not be built or analysed.
    #[error(transparent)]
    Sampled(#[from] SampledError),
    /// A Kalman filter runs only at its design rate.
    #[error(
        "a Kalman filter is designed for one rate ({0} Hz): design one for each rate (pdp-design lqr --estimator kalman --rate HZ)"
    )]
    OneRate(f64),
    /// The search would exceed [`SEARCH_BUDGET`].
    #[error(
        "the search would solve {rates} eigenvalue problems of up to {states} states, beyond its budget; start from a lower --rate"
    )]
    TooLarge {
        /// Rates it would visit.
        rates: usize,
        /// The largest loop's states.
        states: usize,
    },
    /// No stable rate up to the scan's end.
    #[error("no rate up to {0:.0} Hz gives a stable sampled loop")]
    NeverStable(f64),
}

/// A search's loops: everything but the rate, and the count of rates tried.
struct Search<'a> {
    plant: &'a LinearPlant,
    file: &'a ControllerFile,
    velocity: VelocitySource,
    latency_s: f64,
    evaluations: usize,
}

impl<'a> Search<'a> {
    fn new(
        plant: &'a LinearPlant,
        file: &'a ControllerFile,
        velocity: VelocitySource,
        latency_s: f64,
    ) -> Result<Self, RateError> {
        if let Some(k) = file.lqr.as_ref().and_then(|l| l.kalman.as_ref()) {
            return Err(RateError::OneRate(k.rate_hz));
        }
        Ok(Self { plant, file, velocity, latency_s, evaluations: 0 })
    }

    /// Whether the loop at `rate_hz` is stable.
    fn stable(&mut self, rate_hz: f64) -> Result<bool, SampledError> {
        self.evaluations += 1;
        if self.latency_s >= 1.0 / rate_hz {
            return Ok(false); // every command would miss its tick
        }
        let c = DigitalController::of_file(self.file, rate_hz, self.velocity)?;
        Ok(SampledLoop::new(self.plant, &c, rate_hz, self.latency_s)?.stability()?.radius < 1.0)
    }

    /// Narrows a stable rate `good` and an unstable one `bad` to within
    /// 1e-4 of `good` by bisection; the final pair.
    fn bisect(&mut self, mut good: f64, mut bad: f64) -> Result<(f64, f64), SampledError> {
        while (good - bad).abs() > 1e-4 * good {
            let mid = 0.5 * (good + bad);
            if self.stable(mid)? { good = mid } else { bad = mid }
        }
        Ok((good, bad))
    }

    fn bound(&self, stable_hz: f64, unstable_hz: Option<f64>) -> RateBound {
        RateBound { stable_hz, unstable_hz, evaluations: self.evaluations }
    }
}

/// Whether [`lowest_stable_rate`] from `rate_hz` fits its budget (checked
/// before any loop is analysed).
pub fn check_budget(plant: &LinearPlant, file: &ControllerFile, rate_hz: f64) -> Result<(), RateError> {
    let (n, m) = (plant.dof(), plant.inputs());
    let (rates, states) = match &file.pdp {
        Some(pdp) => {
            let top = (pdp.tau_s * rate_hz).round() as usize;
            (top, 2 * n + top * m + m)
        }
        None => (200, 4 * n + m),
    };
    let work: f64 = match &file.pdp {
        Some(_) => (1..=rates).map(|taps| ((2 * n + taps * m + m) as f64).powi(3)).sum(),
        None => rates as f64 * (states as f64).powi(3),
    };
    if work > SEARCH_BUDGET { Err(RateError::TooLarge { rates, states }) } else { Ok(()) }
}

/// The lowest rate below `rate_hz` (whose loop must be stable) down to
/// which every rate of the search is stable.
pub fn lowest_stable_rate(
    plant: &LinearPlant,
    file: &ControllerFile,
    velocity: VelocitySource,
    rate_hz: f64,
    latency_s: f64,
) -> Result<RateBound, RateError> {
    check_budget(plant, file, rate_hz)?;
    let mut search = Search::new(plant, file, velocity, latency_s)?;
    if let Some(pdp) = &file.pdp {
        let mut lowest = (pdp.tau_s * rate_hz).round() as usize;
        while lowest > 1 && search.stable((lowest - 1) as f64 / pdp.tau_s)? {
            lowest -= 1;
        }
        let unstable = (lowest > 1).then(|| (lowest - 1) as f64 / pdp.tau_s);
        return Ok(search.bound(lowest as f64 / pdp.tau_s, unstable));
    }
    let (mut good, mut bad) = (rate_hz, None);
    for _ in 0..200 {
        let next = good * 0.8;
        if next < 1e-3 {
            break;
        }
        if search.stable(next)? {
            good = next;
        } else {
            bad = Some(next);
            break;
        }
    }
    if let Some(low) = bad {
        let (g, b) = search.bisect(good, low)?;
        (good, bad) = (g, Some(b));
    }
    Ok(search.bound(good, bad))
}

/// The first stable rate above `rate_hz` (whose loop is unstable), up to 1 MHz.
pub fn first_stable_rate(
    plant: &LinearPlant,
    file: &ControllerFile,
    velocity: VelocitySource,
    rate_hz: f64,
    latency_s: f64,
) -> Result<RateBound, RateError> {
    const TOP_HZ: f64 = 1e6;
    let mut search = Search::new(plant, file, velocity, latency_s)?;
    if let Some(pdp) = &file.pdp {
        // Rates with a whole number of taps, growing by a quarter.
        let mut taps = ((pdp.tau_s * rate_hz).round() as usize).max(1);
        let mut last_bad = taps;
        loop {
            let r = taps as f64 / pdp.tau_s;
            if r > TOP_HZ {
                return Err(RateError::NeverStable(TOP_HZ));
            }
            if (2 * plant.dof() + taps * plant.inputs()) > 2000 {
                return Err(RateError::TooLarge { rates: search.evaluations, states: taps * plant.inputs() });
            }
            if search.stable(r)? {
                break;
            }
            last_bad = taps;
            taps = (taps + 1).max(taps * 5 / 4);
        }
        while taps - last_bad > 1 {
            let mid = (taps + last_bad) / 2;
            if search.stable(mid as f64 / pdp.tau_s)? { taps = mid } else { last_bad = mid }
        }
        return Ok(search.bound(taps as f64 / pdp.tau_s, Some(last_bad as f64 / pdp.tau_s)));
    }
    let (mut bad, mut good) = (rate_hz, rate_hz * 1.25);
    while !search.stable(good)? {
        bad = good;
        good *= 1.25;
        if good > TOP_HZ {
            return Err(RateError::NeverStable(TOP_HZ));
        }
    }
    let (good, bad) = search.bisect(good, bad)?;
    Ok(search.bound(good, Some(bad)))
}
