//! A message on the network: the bus message's header field by field and
//! its values, little-endian, behind a magic word and the message's kind.
//! The fields are written one by one (not the `#[repr(C)]` bytes), so two
//! hosts agree on a frame whatever their layout; a frame of another kind,
//! a foreign magic, or a length that does not add up is refused whole.
//!
//! Layout: `PDP1` (4 bytes), kind (u32), six u64 words of header, then the
//! values as f64.

use bus::message::{CommandHeader, Header, HopStamps, Message, Owned, StateHeader};

const MAGIC: [u8; 4] = *b"PDP1";
/// Bytes before the values.
const HEAD: usize = 4 + 4 + 6 * 8;

/// A header that travels as six words.
pub trait Framed: Header {
    /// The kind word of its frames.
    const KIND: u32;
    /// Its fields as words.
    fn words(&self) -> [u64; 6];
    /// The header of `words`.
    fn from_words(words: [u64; 6]) -> Self;
    /// The tick it is of: the first word.
    fn seq(&self) -> u64 {
        self.words()[0]
    }
}

fn stamps_words(s: &HopStamps) -> [u64; 3] {
    [s.plant_publish_ns, s.noise_publish_ns, s.command_publish_ns]
}

fn stamps_of(w: &[u64]) -> HopStamps {
    HopStamps { plant_publish_ns: w[3], noise_publish_ns: w[4], command_publish_ns: w[5] }
}

/// Two u32 in one word, the first in the low half.
fn pair(low: u32, high: u32) -> u64 {
    u64::from(low) | (u64::from(high) << 32)
}

fn halves(w: u64) -> (u32, u32) {
    (w as u32, (w >> 32) as u32)
}

impl Framed for StateHeader {
    const KIND: u32 = 1;
    fn words(&self) -> [u64; 6] {
        let [a, b, c] = stamps_words(&self.stamps);
        [self.seq, self.sim_time_ns, pair(self.dof, self.flags), a, b, c]
    }
    fn from_words(w: [u64; 6]) -> Self {
        let (dof, flags) = halves(w[2]);
        Self { seq: w[0], sim_time_ns: w[1], dof, flags, stamps: stamps_of(&w) }
    }
}

impl Framed for CommandHeader {
    const KIND: u32 = 2;
    fn words(&self) -> [u64; 6] {
        let [a, b, c] = stamps_words(&self.stamps);
        [self.seq, self.sim_time_ns, pair(self.inputs, self.reserved), a, b, c]
    }
    fn from_words(w: [u64; 6]) -> Self {
        let (inputs, reserved) = halves(w[2]);
        Self { seq: w[0], sim_time_ns: w[1], inputs, reserved, stamps: stamps_of(&w) }
    }
}

/// Writes the frame of `message` into `out` (cleared first).
pub fn encode<H: Framed>(message: &Message<'_, H>, out: &mut Vec<u8>) {
    out.clear();
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&H::KIND.to_le_bytes());
    for w in message.header.words() {
        out.extend_from_slice(&w.to_le_bytes());
    }
    for v in message.values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// Why a frame was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refused {
    /// Not one of ours (magic), or shorter than a header.
    Foreign,
    /// A frame of another kind (a state where a command was due).
    Kind(u32),
    /// Values that are not whole f64s.
    Length(usize),
}

/// Reads `bytes` into `out` (its buffer reused).
pub fn decode<H: Framed>(bytes: &[u8], out: &mut Owned<H>) -> Result<(), Refused> {
    if bytes.len() < HEAD || bytes[..4] != MAGIC {
        return Err(Refused::Foreign);
    }
    let word = |i: usize| u64::from_le_bytes(bytes[8 + 8 * i..16 + 8 * i].try_into().expect("eight bytes"));
    let kind = u32::from_le_bytes(bytes[4..8].try_into().expect("four bytes"));
    if kind != H::KIND {
        return Err(Refused::Kind(kind));
    }
    let values = &bytes[HEAD..];
    if !values.len().is_multiple_of(8) {
        return Err(Refused::Length(values.len()));
    }
    out.header = H::from_words(std::array::from_fn(word));
    out.values.clear();
    out.values.extend(values.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("eight bytes"))));
    Ok(())
}

/// Whether a message of tick `seq` is new after the newest seen
/// (`last`): a duplicate or an older one (late after a reconnect) is not
/// passed on; the tick policy would refuse it anyway, this keeps it off
/// the host's bus.
pub fn is_fresh(last: Option<u64>, seq: u64) -> bool {
    last.is_none_or(|last| seq > last)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::message::{FLAG_END_OF_RUN, OwnedCommand, OwnedState};

    #[test]
    fn a_state_and_a_command_come_back_bit_for_bit() {
        let mut state = OwnedState::new(7, 7_000_000, &[0.1, -0.0], &[f64::MIN_POSITIVE, 1e300]);
        state.flags = FLAG_END_OF_RUN;
        state.stamps = HopStamps { plant_publish_ns: 1, noise_publish_ns: u64::MAX, command_publish_ns: 3 };
        let mut bytes = Vec::new();
        encode(&state.view(), &mut bytes);
        assert_eq!(bytes.len(), HEAD + 4 * 8);
        let mut back = OwnedState::default();
        decode(&bytes, &mut back).expect("a state frame");
        assert_eq!(back, state);
        assert!(back.values[1].is_sign_negative(), "-0.0 keeps its sign");

        let mut command = OwnedCommand::answering(&state.view(), &[2.5, -1.0, 3.0]);
        command.reserved = 9;
        encode(&command.view(), &mut bytes);
        let mut back = OwnedCommand::zeros(1);
        decode(&bytes, &mut back).expect("a command frame");
        assert_eq!(back, command);
    }

    #[test]
    fn a_foreign_short_or_mistyped_frame_is_refused_whole() {
        let state = OwnedState::new(1, 1, &[1.0], &[2.0]);
        let mut bytes = Vec::new();
        encode(&state.view(), &mut bytes);
        let mut command = OwnedCommand::zeros(1);
        assert_eq!(decode(&bytes, &mut command), Err(Refused::Kind(1)));
        assert_eq!(command, OwnedCommand::zeros(1), "untouched");
        let mut out = OwnedState::default();
        assert_eq!(decode(&bytes[..HEAD - 1], &mut out), Err(Refused::Foreign));
        assert_eq!(decode(&bytes[..bytes.len() - 3], &mut out), Err(Refused::Length(13)));
        let mut foreign = bytes.clone();
        foreign[0] = b'X';
        assert_eq!(decode(&foreign, &mut out), Err(Refused::Foreign));
        assert_eq!(decode(&bytes[..HEAD], &mut out), Ok(()), "a header alone is a message of no values");
    }

    #[test]
    fn only_a_newer_tick_is_fresh() {
        assert!(is_fresh(None, 0));
        assert!(is_fresh(Some(4), 5));
        assert!(!is_fresh(Some(5), 5), "a duplicate");
        assert!(!is_fresh(Some(5), 3), "late, after a newer one");
    }
}
