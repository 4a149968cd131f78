//! The one-line error of a command, and its exit status.

use std::fmt;

/// What went wrong, in one line.
#[derive(Debug)]
pub enum CliError {
    /// The input is wrong (a file, a flag, a design that cannot be made):
    /// exit status 2.
    Input(String),
    /// A computation failed on valid input: exit status 1.
    Failed(String),
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input(_) => 2,
            Self::Failed(_) => 1,
        }
    }

    pub fn input(msg: impl fmt::Display) -> Self {
        Self::Input(msg.to_string())
    }

    pub fn failed(msg: impl fmt::Display) -> Self {
        Self::Failed(msg.to_string())
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Input(m) | Self::Failed(m) => f.write_str(m),
        }
    }
}

impl From<wire::FileError> for CliError {
    fn from(e: wire::FileError) -> Self {
        Self::Input(e.to_string())
    }
}

impl From<designer::spectrum::SpectrumError> for CliError {
    fn from(e: designer::spectrum::SpectrumError) -> Self {
        Self::Failed(format!("spectrum: {e}"))
    }
}
