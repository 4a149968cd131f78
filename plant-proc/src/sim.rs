//! The plant over one tick: `M(q) q'' + h(q, q') = B(q) u` integrated by RK4
//! (the same model code the designer linearizes), with `u` held piecewise
//! constant between the instants commands arrived.

use bus::message::StateHeader;
use models::{Plant, Rk4};

/// The inputs that take effect over one tick, each from an offset (ns
/// after the tick's start, 0 up to one period), in time order: m values
/// each, in one buffer that is reused, so a tick allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct Switches {
    m: usize,
    offsets: Vec<u64>,
    inputs: Vec<f64>,
}

impl Switches {
    /// Room for `capacity` switches of `m` inputs.
    pub fn with_capacity(m: usize, capacity: usize) -> Self {
        Self { m, offsets: Vec::with_capacity(capacity), inputs: Vec::with_capacity(capacity * m) }
    }

    /// `list` as switches of `m` inputs (a test's).
    pub fn of(m: usize, list: &[(u64, &[f64])]) -> Self {
        let mut s = Self::with_capacity(m, list.len());
        for (offset, u) in list {
            s.push(*offset, u);
        }
        s
    }

    /// None.
    pub fn clear(&mut self) {
        self.offsets.clear();
        self.inputs.clear();
    }

    /// Input `u` (m values) from `offset_ns` on.
    pub fn push(&mut self, offset_ns: u64, u: &[f64]) {
        debug_assert_eq!(u.len(), self.m);
        self.offsets.push(offset_ns);
        self.inputs.extend_from_slice(u);
    }

    /// Each switch: its offset and its input.
    pub fn iter(&self) -> impl Iterator<Item = (u64, &[f64])> {
        self.offsets.iter().copied().zip(self.inputs.chunks_exact(self.m.max(1)))
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }
}

/// The simulated plant: state, tick counter, held input.
#[derive(Debug, Clone)]
pub struct PlantSim {
    plant: Plant,
    rk4: Rk4,
    q: Vec<f64>,
    qd: Vec<f64>,
    u: Vec<f64>,
    tick: u64,
    rate_hz: u32,
    substeps: u32,
}

impl PlantSim {
    /// `plant` at rest at positions `q0`, input zero, ticking at `rate_hz`
    /// with `substeps` RK4 steps per tick.
    pub fn new(plant: Plant, q0: &[f64], rate_hz: u32, substeps: u32) -> Self {
        let (n, m) = (plant.dof(), plant.inputs());
        Self {
            rk4: Rk4::new(n),
            plant,
            q: q0.to_vec(),
            qd: vec![0.0; n],
            u: vec![0.0; m],
            tick: 0,
            rate_hz,
            substeps: substeps.max(1),
        }
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The current tick k (the state is at `t_k`).
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Positions at `t_k`.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Velocities at `t_k`.
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }

    /// The input held at the end of the last tick.
    pub fn input(&self) -> &[f64] {
        &self.u
    }

    /// One period, ns.
    pub fn period_ns(&self) -> u64 {
        1_000_000_000 / u64::from(self.rate_hz)
    }

    /// `t_k` of tick `k`, ns.
    pub fn sim_time_ns(&self, k: u64) -> u64 {
        (u128::from(k) * 1_000_000_000 / u128::from(self.rate_hz)) as u64
    }

    /// The header of tick k's measurement (hop stamps left to the caller);
    /// its values are [`Self::q`] and [`Self::qd`].
    pub fn header(&self) -> StateHeader {
        StateHeader::new(self.tick, self.sim_time_ns(self.tick), self.q.len())
    }

    /// Integrates tick k to k + 1: the held input until the first switch,
    /// then each switch's input until the next (switches in time order; an
    /// offset of a whole period or more takes effect at the next tick).
    /// Allocates nothing.
    pub fn advance(&mut self, switches: &Switches) {
        let period = self.period_ns();
        let mut from = 0;
        for (offset_ns, u) in switches.iter() {
            let edge = offset_ns.min(period);
            self.integrate(from, edge);
            from = from.max(edge);
            self.u.copy_from_slice(u);
        }
        self.integrate(from, period);
        self.tick += 1;
    }

    /// RK4 from `from` to `to` ns into the tick with the held input, in
    /// steps no longer than a period / substeps.
    fn integrate(&mut self, from: u64, to: u64) {
        if to <= from {
            return;
        }
        let fraction = (to - from) as f64 / self.period_ns() as f64;
        let steps = (fraction * f64::from(self.substeps)).ceil().max(1.0);
        let h = 1.0 / f64::from(self.rate_hz) * fraction / steps;
        for _ in 0..steps as u32 {
            self.rk4.step(&self.plant, &mut self.q, &mut self.qd, &self.u, h);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wire::PlantFile;

    /// q'' = u on one coordinate: closed forms for piecewise-constant u.
    fn double_integrator() -> Plant {
        let text = "[linear]\nmass = [[1.0]]\nstiffness = [[0.0]]\ninput = [[1.0]]\n";
        Plant::from_file(&PlantFile::from_toml_str("p.toml", text).expect("valid"))
    }

    #[test]
    fn held_input_gives_the_closed_form() {
        let mut sim = PlantSim::new(double_integrator(), &[0.0], 1000, 1);
        sim.advance(&Switches::of(1, &[(0, &[2.0])]));
        // q = t^2 at t = 1 ms (RK4 is exact on a quadratic).
        assert!((sim.q()[0] - 1e-6).abs() < 1e-18 && (sim.qd()[0] - 2e-3).abs() < 1e-15);
        assert_eq!((sim.tick(), sim.input()), (1, &[2.0][..]));
    }

    /// A command arriving mid-tick acts only from its arrival: u = 0 for
    /// 0.25 ms, then 4: q = 4 (0.75 ms)^2 / 2, q' = 4 * 0.75 ms.
    #[test]
    fn a_command_acts_from_the_instant_it_arrived() {
        let mut sim = PlantSim::new(double_integrator(), &[0.0], 1000, 4);
        sim.advance(&Switches::of(1, &[(250_000, &[4.0])]));
        let t = 0.75e-3;
        assert!((sim.q()[0] - 2.0 * t * t).abs() < 1e-18, "{}", sim.q()[0]);
        assert!((sim.qd()[0] - 4.0 * t).abs() < 1e-15);
    }

    #[test]
    fn several_switches_and_a_switch_at_the_end() {
        let mut sim = PlantSim::new(double_integrator(), &[0.0], 1000, 1);
        sim.advance(&Switches::of(1, &[(0, &[1.0]), (500_000, &[-1.0]), (1_000_000, &[7.0])]));
        // +1 for 0.5 ms then -1 for 0.5 ms: q' = 0, q = (0.5 ms)^2.
        assert!(sim.qd()[0].abs() < 1e-15 && (sim.q()[0] - 0.25e-6).abs() < 1e-18);
        assert_eq!(sim.input(), &[7.0]);
        assert_eq!(sim.sim_time_ns(3), 3_000_000);
    }
}
