//! Columns of one stream between two drains: the tick, the simulated time
//! and a fixed number of values per row, ready for one `send_columns` call.

/// One entity's rows since the last drain.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    width: usize,
    /// Tick of each row.
    pub ticks: Vec<i64>,
    /// Simulated time of each row, ns.
    pub times_ns: Vec<i64>,
    /// `width` values per row, row after row.
    pub values: Vec<f64>,
}

impl Columns {
    /// Rows of `width` values.
    pub fn new(width: usize) -> Self {
        Self { width, ticks: Vec::new(), times_ns: Vec::new(), values: Vec::new() }
    }

    /// Values per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.ticks.len()
    }

    /// Whether no row is held.
    pub fn is_empty(&self) -> bool {
        self.ticks.is_empty()
    }

    /// Appends a row (`values` has `width` entries).
    pub fn push(&mut self, tick: u64, time_ns: u64, values: &[f64]) {
        debug_assert_eq!(values.len(), self.width);
        self.ticks.push(tick as i64);
        self.times_ns.push(time_ns as i64);
        self.values.extend_from_slice(values);
    }

    /// Empties the columns, keeping their capacity.
    pub fn clear(&mut self) {
        self.ticks.clear();
        self.times_ns.clear();
        self.values.clear();
    }
}

/// Counts the samples of a stream that never reached the recorder, from the
/// jumps in their tick numbers: overwritten in its buffer, or never
/// published (a tick the loop itself lost).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Losses {
    last: Option<u64>,
    /// Samples received.
    pub received: u64,
    /// Ticks skipped over.
    pub lost: u64,
}

impl Losses {
    /// Sample `seq` arrived; returns false for a repeated or older tick.
    pub fn saw(&mut self, seq: u64) -> bool {
        if let Some(last) = self.last {
            if seq <= last {
                return false;
            }
            self.lost += seq - last - 1;
        } else {
            self.lost += seq;
        }
        self.last = Some(seq);
        self.received += 1;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_accumulate_and_clear() {
        let mut c = Columns::new(2);
        c.push(3, 3_000_000, &[1.0, 2.0]);
        c.push(4, 4_000_000, &[3.0, 4.0]);
        assert_eq!((c.len(), c.values.as_slice(), c.ticks.as_slice()), (2, &[1.0, 2.0, 3.0, 4.0][..], &[3, 4][..]));
        c.clear();
        assert!(c.is_empty());
    }

    #[test]
    fn losses_are_the_skipped_ticks() {
        let mut l = Losses::default();
        for seq in [0, 1, 2, 5, 6, 6, 4, 9] {
            l.saw(seq);
        }
        // Missing: 3, 4 (before 5) and 7, 8; the late 4 and the repeated 6 are refused.
        assert_eq!((l.received, l.lost), (6, 4));
        let mut late_start = Losses::default();
        late_start.saw(10);
        assert_eq!(late_start.lost, 10);
    }
}
