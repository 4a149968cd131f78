//! Every tick's state and held input, kept in memory during the run (no
//! file I/O in the loop) and written as CSV at the end. Floats are written
//! in Rust's shortest round-trip form, so a trace compares bit for bit.

use std::fmt::Write as _;

/// The per-tick record.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    dof: usize,
    inputs: usize,
    /// Per tick: k, then q (n), q' (n), u (m).
    rows: Vec<f64>,
}

impl Trace {
    /// Room for `ticks` ticks of a plant with `dof` coordinates and `inputs` inputs.
    pub fn with_capacity(dof: usize, inputs: usize, ticks: usize) -> Self {
        Self { dof, inputs, rows: Vec::with_capacity(ticks * (1 + 2 * dof + inputs)) }
    }

    /// Tick k: state at `t_k` and the input held over the tick.
    pub fn push(&mut self, k: u64, q: &[f64], qd: &[f64], u: &[f64]) {
        self.rows.push(k as f64);
        self.rows.extend_from_slice(q);
        self.rows.extend_from_slice(qd);
        self.rows.extend_from_slice(u);
    }

    /// The CSV text: a header `tick,q0..,qd0..,u0..` then one line per tick.
    pub fn to_csv(&self, names: &[String]) -> String {
        let mut out = String::from("tick");
        for n in names {
            let _ = write!(out, ",{n}");
        }
        for n in names {
            let _ = write!(out, ",{n}_rate");
        }
        for i in 0..self.inputs {
            let _ = write!(out, ",u{i}");
        }
        out.push('\n');
        for row in self.rows.chunks_exact(1 + 2 * self.dof + self.inputs) {
            let _ = write!(out, "{}", row[0] as u64);
            for v in &row[1..] {
                let _ = write!(out, ",{v:?}");
            }
            out.push('\n');
        }
        out
    }
}
