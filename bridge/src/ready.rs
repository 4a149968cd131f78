//! Who is where, in zenoh's key space: a domain's keys all start
//! `pdp/DOMAIN/`, so two domains on one network never meet. Each side's
//! bridge declares a liveliness token as it starts (length 0: present) and
//! another once its host is ready (the plant's: noise-proc publishes the
//! sensor stream; the controller's: controller-proc publishes commands),
//! naming the message length it carries; both carry the fingerprint of its
//! plant file. zenoh withdraws the tokens when the bridge ends or its host
//! is lost.

/// The side of the loop a host carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Side {
    /// plant-proc, noise-proc and the recorder: sends sensor samples,
    /// receives commands.
    Plant,
    /// controller-proc: receives sensor samples, sends commands.
    Controller,
}

impl Side {
    /// Its name in keys and messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Plant => "plant",
            Self::Controller => "controller",
        }
    }

    /// The other side.
    pub fn other(self) -> Self {
        match self {
            Self::Plant => Self::Controller,
            Self::Controller => Self::Plant,
        }
    }
}

/// A side that is ready.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ready {
    /// Which.
    pub side: Side,
    /// The length of the messages it sends: 2n (sensor) or m (command);
    /// 0: present, not yet ready.
    pub values: usize,
    /// [`fingerprint`] of its plant file.
    pub fingerprint: u64,
}

/// The key of the sensor stream of `domain`.
pub fn sensor_key(domain: &str) -> String {
    format!("pdp/{domain}/sensor")
}

/// The key of the command stream of `domain`.
pub fn command_key(domain: &str) -> String {
    format!("pdp/{domain}/command")
}

/// The key expression of `side`'s tokens in `domain`.
pub fn tokens_of(domain: &str, side: Side) -> String {
    format!("pdp/{domain}/ready/{}/**", side.name())
}

impl Ready {
    /// Its token's key in `domain`.
    pub fn key(&self, domain: &str) -> String {
        format!("pdp/{domain}/ready/{}/{}/{:016x}", self.side.name(), self.values, self.fingerprint)
    }

    /// The token of `key`, if it is one of `domain`'s.
    pub fn parse(domain: &str, key: &str) -> Option<Self> {
        let rest = key.strip_prefix(&format!("pdp/{domain}/ready/"))?;
        let mut parts = rest.split('/');
        let side = match parts.next()? {
            "plant" => Side::Plant,
            "controller" => Side::Controller,
            _ => return None,
        };
        let values = parts.next()?.parse().ok()?;
        let fingerprint = u64::from_str_radix(parts.next()?, 16).ok()?;
        parts.next().is_none().then_some(Self { side, values, fingerprint })
    }
}

/// The fingerprint of a plant file's content (FNV-1a over its parsed form,
/// so comments and layout do not count, every number does).
pub fn fingerprint(plant: &wire::PlantFile) -> u64 {
    format!("{plant:?}").bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_names_its_domain_side_length_and_plant() {
        let ready = Ready { side: Side::Controller, values: 3, fingerprint: 0xabc };
        let key = ready.key("lab-1");
        assert_eq!(key, "pdp/lab-1/ready/controller/3/0000000000000abc");
        assert_eq!(Ready::parse("lab-1", &key), Some(ready));
        assert_eq!(Ready::parse("lab", &key), None, "another domain's");
        for bad in ["pdp/lab-1/ready/noise/3/1", "pdp/lab-1/ready/plant/x/1", "pdp/lab-1/ready/plant/3/1/9"] {
            assert_eq!(Ready::parse("lab-1", bad), None, "{bad}");
        }
        assert_eq!(Side::Plant.other(), Side::Controller);
    }

    #[test]
    fn the_fingerprint_sees_the_numbers_not_the_layout() {
        let root = std::path::PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it")).join("..");
        let text = std::fs::read_to_string(root.join("plants/dip-cart.toml")).expect("the cart");
        let plant = |t: &str| wire::PlantFile::from_toml_str("p.toml", t).expect("a plant file");
        let same = plant(&format!("# another comment\n{text}"));
        assert_eq!(fingerprint(&plant(&text)), fingerprint(&same));
        let other = std::fs::read_to_string(root.join("plants/manipulator.toml")).expect("the manipulator");
        assert_ne!(fingerprint(&plant(&text)), fingerprint(&plant(&other)));
    }
}
