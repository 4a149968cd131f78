//! Domains: `--domain NAME` on every program maps to the iceoryx2 prefix
//! `NAME_`, so stacks (and parallel tests) never see each other. A domain's
//! processes are woken by its [`WakePath`].

use iceoryx2::prelude::{Config, FileName, SemanticString};

use super::wake::WakePath;

/// The domain used when none is given.
pub const DEFAULT_DOMAIN: &str = "pdp";

/// A validated domain name: 1 to 32 characters of `[A-Za-z0-9-]`, starting
/// with a letter or digit. Anything else (`/`, `..`, spaces, shell or glob
/// characters) is refused, because the name becomes part of file names in
/// `/dev/shm` and `/tmp/iceoryx2`; so is `_`, which ends the prefix, so that
/// no domain's prefix starts another's.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Domain {
    name: String,
    wake: WakePath,
}

impl Domain {
    /// Validates `name`.
    pub fn new(name: &str) -> Result<Self, String> {
        let ok_char = |c: char| c.is_ascii_alphanumeric() || c == '-';
        if name.is_empty() || name.len() > 32 {
            return Err(format!("--domain {name:?}: must be 1 to 32 characters"));
        }
        if let Some(c) = name.chars().find(|c| !ok_char(*c)) {
            return Err(format!("--domain {name:?}: character {c:?} is not allowed (use letters, digits and '-')"));
        }
        if !name.starts_with(|c: char| c.is_ascii_alphanumeric()) {
            return Err(format!("--domain {name:?}: must start with a letter or a digit"));
        }
        Ok(Self { name: name.to_owned(), wake: WakePath::default() })
    }

    /// This domain, its inlets woken by `wake`.
    pub fn with_wake_path(self, wake: WakePath) -> Self {
        Self { wake, ..self }
    }

    /// The name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// How this process's inlets sleep.
    pub fn wake_path(&self) -> WakePath {
        self.wake
    }

    /// The iceoryx2 prefix of this domain's files: `NAME_`.
    pub fn prefix(&self) -> String {
        format!("{}_", self.name)
    }

    /// The iceoryx2 configuration of this domain: the defaults with this
    /// domain's prefix (never a config file found through the working
    /// directory).
    pub fn config(&self) -> Config {
        let mut config = Config::default();
        // The name was validated: a short file name of safe characters.
        if let Ok(prefix) = FileName::new(self.prefix().as_bytes()) {
            config.global.prefix = prefix;
        }
        config
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safe_names_pass_and_unsafe_ones_are_refused() {
        for ok in ["pdp", "t123-run-4", "A"] {
            assert!(Domain::new(ok).is_ok(), "{ok}");
        }
        for bad in ["", "a/b", "..", "../x", "a.b", "a b", "-x", "_x", "a*", "x;rm", "t1_x", &"x".repeat(33)] {
            let err = Domain::new(bad).expect_err(bad);
            assert!(err.starts_with("--domain"), "{err}");
        }
        assert_eq!(Domain::new("t1").expect("valid").prefix(), "t1_");
    }
}
