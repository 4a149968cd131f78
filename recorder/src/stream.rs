//! Bus samples turned into Rerun data: time series gathered into
//! [`Columns`] and sent in one `send_columns` call per entity and drain,
//! on the timelines `tick` and `sim_time`; the mechanism drawn at about
//! 60 frames per simulated second; events as a text log.

use std::time::Duration;

use bus::message::{Command, EventKind, PlantEvent, StateSample};
use rerun::{
    Boxes2D, LineStrips2D, Points2D, RecordingStream, RecordingStreamResult, Scalars, TextLog, TextLogLevel, TimeColumn,
};

use crate::batch::{Columns, Losses};
use crate::mechanism::Mechanism;
use crate::scene;

/// The true state of recent ticks, to compute the injected noise.
const TRUTH_RING: usize = 4096;

/// What the recorder lost and logged, per stream.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Plant measurements.
    pub measurement: Losses,
    /// Sensor samples.
    pub sensor: Losses,
    /// Commands.
    pub command: Losses,
    /// Plant events received.
    pub events: u64,
    /// Deadline misses among them.
    pub misses: u64,
}

/// One run's recording.
pub struct Recorder {
    rec: RecordingStream,
    dof: usize,
    inputs: usize,
    mechanism: Option<Mechanism>,
    draw_every: u64,
    position: Columns,
    velocity: Columns,
    sensor_position: Columns,
    sensor_velocity: Columns,
    noise: Columns,
    command: Columns,
    latency: Columns,
    /// The ticks of the true positions kept, by `seq % TRUTH_RING`, and
    /// the positions (`dof` each).
    truth_seq: Vec<u64>,
    truth_q: Vec<f64>,
    /// Sensor samples of this drain (tick, time; positions `dof` each),
    /// whose noise is computed at [`Recorder::send`].
    sensed: Vec<(u64, u64)>,
    /// The newest measurement's tick.
    newest_truth: Option<u64>,
    sensed_q: Vec<f64>,
    /// One tick's noise.
    noise_row: Vec<f64>,
    counts: Counts,
}

impl Recorder {
    /// Records into `rec` a plant of `dof` coordinates and `inputs` inputs
    /// ticking at `rate_hz`, drawing `mechanism` if there is one.
    pub fn new(rec: RecordingStream, dof: usize, inputs: usize, rate_hz: u32, mechanism: Option<Mechanism>) -> Self {
        Self {
            rec,
            dof,
            inputs,
            mechanism,
            draw_every: u64::from(rate_hz.div_ceil(60).max(1)),
            position: Columns::new(dof),
            velocity: Columns::new(dof),
            sensor_position: Columns::new(dof),
            sensor_velocity: Columns::new(dof),
            noise: Columns::new(dof),
            command: Columns::new(inputs),
            latency: Columns::new(scene::LATENCY_SERIES.len()),
            truth_seq: vec![u64::MAX; TRUTH_RING],
            truth_q: vec![0.0; TRUTH_RING * dof],
            sensed: Vec::new(),
            newest_truth: None,
            sensed_q: Vec::new(),
            noise_row: vec![0.0; dof],
            counts: Counts::default(),
        }
    }

    /// The stream.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// What was received and lost so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// A plant measurement.
    pub fn measurement(&mut self, s: &StateSample<'_>) -> RecordingStreamResult<()> {
        if !s.is_of(self.dof) || !self.counts.measurement.saw(s.seq) {
            return Ok(());
        }
        self.position.push(s.seq, s.sim_time_ns, s.positions());
        self.velocity.push(s.seq, s.sim_time_ns, s.velocities());
        let slot = (s.seq % TRUTH_RING as u64) as usize;
        self.truth_seq[slot] = s.seq;
        self.newest_truth = Some(self.newest_truth.map_or(s.seq, |m| m.max(s.seq)));
        self.truth_q[slot * self.dof..(slot + 1) * self.dof].copy_from_slice(s.positions());
        if s.seq == 0 {
            self.note(s.seq, s.sim_time_ns, TextLogLevel::INFO, "run start: the plant published tick 0".to_owned())?;
        }
        match self.mechanism {
            Some(m) if s.seq.is_multiple_of(self.draw_every) || s.is_end_of_run() => self.draw(m, s),
            _ => Ok(()),
        }
    }

    /// A sensor sample. Its noise (sensor minus true) is computed at
    /// [`Recorder::send`], once its measurement has come: drain the sensor
    /// before the measurement, so the measurement of a sensor sample
    /// drained has mostly arrived by then; one that has not waits a drain
    /// (each process sends its stream's sample after it woke the next,
    /// `bus::Outlet::follow`, so noise-proc's can come before the plant's).
    pub fn sensor(&mut self, s: &StateSample<'_>) -> RecordingStreamResult<()> {
        if !s.is_of(self.dof) || !self.counts.sensor.saw(s.seq) {
            return Ok(());
        }
        self.sensor_position.push(s.seq, s.sim_time_ns, s.positions());
        self.sensor_velocity.push(s.seq, s.sim_time_ns, s.velocities());
        self.sensed.push((s.seq, s.sim_time_ns));
        self.sensed_q.extend_from_slice(s.positions());
        Ok(())
    }

    /// The injected noise of the sensor samples drained so far whose
    /// measurement has come. One whose measurement has not waits for the
    /// next drain, unless a newer measurement came (then its own was lost).
    fn noise_of_sensed(&mut self) {
        let n = self.dof;
        let mut waiting = 0;
        for j in 0..self.sensed.len() {
            let (seq, t) = self.sensed[j];
            let slot = (seq % TRUTH_RING as u64) as usize;
            if self.truth_seq[slot] == seq {
                let (sensed, truth) = (&self.sensed_q[j * n..(j + 1) * n], &self.truth_q[slot * n..(slot + 1) * n]);
                for (v, (a, b)) in self.noise_row.iter_mut().zip(sensed.iter().zip(truth)) {
                    *v = a - b;
                }
                self.noise.push(seq, t, &self.noise_row);
            } else if self.newest_truth.is_none_or(|m| m < seq) {
                self.sensed[waiting] = (seq, t);
                self.sensed_q.copy_within(j * n..(j + 1) * n, waiting * n);
                waiting += 1;
            }
        }
        self.sensed.truncate(waiting);
        self.sensed_q.truncate(waiting * n);
    }

    /// A command, with its hop latencies.
    pub fn command(&mut self, c: &Command<'_>) -> RecordingStreamResult<()> {
        if c.inputs as usize != self.inputs || c.values.len() != self.inputs || !self.counts.command.saw(c.seq) {
            return Ok(());
        }
        self.command.push(c.seq, c.sim_time_ns, c.input());
        let st = c.stamps;
        let us = |a: u64, b: u64| a.saturating_sub(b) as f64 / 1000.0;
        let hops = [
            us(st.noise_publish_ns, st.plant_publish_ns),
            us(st.command_publish_ns, st.noise_publish_ns),
            us(st.command_publish_ns, st.plant_publish_ns),
        ];
        self.latency.push(c.seq, c.sim_time_ns, &hops);
        Ok(())
    }

    /// A plant event; returns whether it ends the run.
    pub fn event(&mut self, e: &PlantEvent) -> RecordingStreamResult<bool> {
        self.counts.events += 1;
        match e.kind() {
            Some(EventKind::DeadlineMiss) => {
                self.counts.misses += 1;
                self.note(
                    e.seq,
                    e.sim_time_ns,
                    TextLogLevel::WARN,
                    format!("deadline miss: no command for tick {} by the next tick", e.seq),
                )?;
                self.rec.log(scene::MISSES, &Scalars::single(self.counts.misses as f64))?;
                Ok(false)
            }
            Some(EventKind::WatchdogTrip) => {
                let text = format!("watchdog: safe state from tick {} (commands missing)", e.seq);
                self.note(e.seq, e.sim_time_ns, TextLogLevel::ERROR, text)?;
                Ok(false)
            }
            Some(EventKind::WatchdogResume) => {
                let text = format!("watchdog: commands apply again from tick {}", e.seq);
                self.note(e.seq, e.sim_time_ns, TextLogLevel::INFO, text)?;
                Ok(false)
            }
            Some(EventKind::CommandRejected) => {
                let text = format!("command for tick {} rejected (wrong size or not finite)", e.seq);
                self.note(e.seq, e.sim_time_ns, TextLogLevel::ERROR, text)?;
                Ok(false)
            }
            Some(EventKind::CommandClamped) => {
                let text = format!("command for tick {} clamped to the plant's input limit", e.seq);
                self.note(e.seq, e.sim_time_ns, TextLogLevel::WARN, text)?;
                Ok(false)
            }
            Some(EventKind::EndOfRun) => {
                self.note(e.seq, e.sim_time_ns, TextLogLevel::INFO, format!("run end after {} ticks", e.seq))?;
                Ok(true)
            }
            None => {
                self.note(e.seq, e.sim_time_ns, TextLogLevel::WARN, format!("unknown plant event kind {}", e.kind))?;
                Ok(false)
            }
        }
    }

    /// A line in the events log at tick `seq`.
    pub fn note(&self, seq: u64, sim_time_ns: u64, level: &str, text: String) -> RecordingStreamResult<()> {
        self.at(seq, sim_time_ns);
        self.rec.log(scene::EVENTS, &TextLog::new(text).with_level(level))
    }

    fn at(&self, seq: u64, sim_time_ns: u64) {
        self.rec.set_time_sequence("tick", seq as i64);
        self.rec.set_time("sim_time", Duration::from_nanos(sim_time_ns));
    }

    fn draw(&self, m: Mechanism, s: &StateSample<'_>) -> RecordingStreamResult<()> {
        let q = s.positions();
        let d = m.draw(q[0], q.get(1).copied().unwrap_or(0.0));
        self.at(s.seq, s.sim_time_ns);
        self.rec.log(scene::LINKS, &LineStrips2D::new([d.links]).with_radii([0.006]).with_colors([[230, 230, 230]]))?;
        self.rec.log(scene::JOINTS, &Points2D::new(d.links).with_radii([0.012]).with_colors([[200, 30, 30]]))?;
        if let Some((centre, size)) = d.cart {
            self.rec
                .log(scene::CART, &Boxes2D::from_centers_and_sizes([centre], [size]).with_colors([[80, 80, 200]]))?;
        }
        Ok(())
    }

    /// Sends every column gathered since the last call, one call per entity.
    pub fn send(&mut self) -> RecordingStreamResult<()> {
        self.noise_of_sensed();
        let rec = &self.rec;
        for (path, cols) in [
            (scene::POSITION, &mut self.position),
            (scene::VELOCITY, &mut self.velocity),
            (scene::SENSOR_POSITION, &mut self.sensor_position),
            (scene::SENSOR_VELOCITY, &mut self.sensor_velocity),
            (scene::NOISE, &mut self.noise),
            (scene::COMMAND, &mut self.command),
            (scene::LATENCY, &mut self.latency),
        ] {
            if cols.is_empty() {
                continue;
            }
            let times = [
                TimeColumn::new_sequence("tick", cols.ticks.iter().copied()),
                TimeColumn::new_duration_nanos("sim_time", cols.times_ns.iter().copied()),
            ];
            let rows = std::iter::repeat_n(cols.width(), cols.len());
            rec.send_columns(path, times, Scalars::new(cols.values.iter().copied()).columns(rows)?)?;
            cols.clear();
        }
        Ok(())
    }
}
