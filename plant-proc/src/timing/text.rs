//! The trace file: writing it, and reading it back strictly (a truncated,
//! corrupt or acausal trace is refused with the line that is wrong).

use std::fmt::Write as _;
use std::path::Path;

use wire::FileError;

use super::{Arrival, TickState, TimingTrace, TraceHeader};

const MAGIC: &str = "# pdp-timing-trace 1";
const COLUMNS: &str = "tick,late_ns,state,arrivals";

impl TimingTrace {
    /// The file's text.
    pub fn to_text(&self) -> String {
        let period = self.period_ns();
        let mut out = format!(
            "{MAGIC}\n# rate_hz {}\n# ticks {}\n# mode {}\n{COLUMNS}\n",
            self.header.rate_hz,
            self.ticks(),
            self.header.mode
        );
        let mut next = 0;
        for k in 0..self.ticks() {
            let _ = write!(out, "{k},{},{},", self.late_ns[k as usize], self.states[k as usize].name());
            let mut first = true;
            while let Some(a) = self.arrivals.get(next).filter(|a| a.tick == k) {
                let offset = a.at_ns as i128 - (k * period) as i128;
                let _ = write!(out, "{}{}@{offset}", if first { "" } else { ";" }, a.seq);
                first = false;
                next += 1;
            }
            out.push('\n');
        }
        out
    }

    /// Reads the trace file at `path`.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        Self::parse(path, &wire::read_text(path)?)
    }

    /// Parses trace text (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, FileError> {
        let at = |line: usize, msg: String| FileError::new(path, format!("line {line}"), msg);
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
        let mut next_line =
            |what: &str| lines.next().ok_or_else(|| FileError::new(path, "file", format!("truncated: no {what}")));
        let (n, magic) = next_line("header")?;
        if magic != MAGIC {
            return Err(at(n, format!("not a timing trace (expected {MAGIC:?})")));
        }
        let mut field = |name: &str| -> Result<(usize, String), FileError> {
            let (n, line) = next_line(name)?;
            let value = line
                .strip_prefix(&format!("# {name} "))
                .ok_or_else(|| at(n, format!("expected \"# {name} VALUE\"")))?;
            Ok((n, value.to_owned()))
        };
        let (n, rate) = field("rate_hz")?;
        let rate_hz: u32 = rate
            .parse()
            .ok()
            .filter(|r| *r > 0 && 1_000_000_000 % r == 0)
            .ok_or_else(|| at(n, format!("rate_hz {rate}: a rate that divides 1e9")))?;
        let (n, ticks) = field("ticks")?;
        let ticks: u64 = ticks.parse().map_err(|_| at(n, format!("ticks {ticks}: not a count")))?;
        let (_, mode) = field("mode")?;
        let (n, columns) = next_line("column header")?;
        if columns != COLUMNS {
            return Err(at(n, format!("expected the columns {COLUMNS:?}")));
        }
        let period = 1_000_000_000 / u64::from(rate_hz);
        let (mut late_all, mut states, mut all) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..ticks {
            let (n, line) =
                lines.next().ok_or_else(|| FileError::new(path, "file", format!("truncated: {k} of {ticks} ticks")))?;
            let parts: Vec<&str> = line.splitn(4, ',').collect();
            let [tick, late, state, arrivals] = parts[..] else {
                return Err(at(n, format!("expected 4 fields ({COLUMNS}), found {}", parts.len())));
            };
            if tick.parse::<u64>().ok() != Some(k) {
                return Err(at(n, format!("tick {tick}: expected tick {k}")));
            }
            let late_ns = late.parse().map_err(|_| at(n, format!("late_ns {late}: not a count of ns")))?;
            let state = match state {
                "on-time" => TickState::OnTime,
                "missed" => TickState::Missed,
                "safe" => TickState::Safe,
                other => return Err(at(n, format!("state {other:?}: on-time, missed or safe"))),
            };
            let mut last = 0;
            for item in arrivals.split(';').filter(|s| !s.is_empty()) {
                let (seq, offset) =
                    item.split_once('@').ok_or_else(|| at(n, format!("arrival {item:?}: expected seq@offset_ns")))?;
                let (Ok(seq), Ok(offset)) = (seq.parse::<u64>(), offset.parse::<i64>()) else {
                    return Err(at(n, format!("arrival {item:?}: expected seq@offset_ns")));
                };
                let at_ns = (k * period) as i128 + i128::from(offset);
                if seq > k || at_ns < (seq * period) as i128 {
                    return Err(at(
                        n,
                        format!("arrival {item:?}: command {seq} arrives before its tick began (corrupt)"),
                    ));
                }
                let at_ns = at_ns as u64;
                if at_ns < last {
                    return Err(at(n, format!("arrival {item:?}: arrivals out of order (corrupt)")));
                }
                last = at_ns;
                all.push(Arrival { tick: k, seq, at_ns });
            }
            late_all.push(late_ns);
            states.push(state);
        }
        if let Some((n, extra)) = lines.find(|(_, l)| !l.trim().is_empty()) {
            return Err(at(n, format!("{extra:?} after the last of {ticks} ticks (corrupt)")));
        }
        if !text.ends_with('\n') && ticks > 0 {
            return Err(FileError::new(path, "file", "truncated: the last line is incomplete"));
        }
        Ok(Self { header: TraceHeader { rate_hz, mode }, late_ns: late_all, states, arrivals: all, overflow: 0 })
    }
}
