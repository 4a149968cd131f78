//! What every program of the toolkit does with its command line and its
//! errors: a usage error is one line and exit status 2; bad input is one line
//! and 2; a failure on valid input is one line and 1.

use std::fmt;
use std::process::ExitCode;

/// Parses the command line of `program`. A usage error is printed as one
/// line (clap's message up to its usage block) and turned into exit status 2;
/// `--help` and `--version` print and exit 0.
pub fn parse<C: clap::Parser>(program: &str) -> Result<C, ExitCode> {
    match C::try_parse() {
        Ok(cli) => Ok(cli),
        Err(e) if e.use_stderr() => {
            let text = e.to_string();
            let lines: Vec<&str> = text
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty() && !l.starts_with("tip:"))
                .collect();
            say_line(&format!("{program}: {} (see --help)", lines.join(" ").trim_start_matches("error: ")));
            Err(ExitCode::from(2))
        }
        Err(e) => {
            let _ = e.print();
            Err(ExitCode::SUCCESS)
        }
    }
}

/// Writes `text` and a newline to stderr in one `write` call, so that the
/// lines of the processes of a set, which share the launcher's stderr, never
/// interleave mid-line (`eprintln!` may write a line in pieces).
pub fn say_line(text: &str) {
    let mut line = String::with_capacity(text.len() + 1);
    line.push_str(text);
    line.push('\n');
    let _ = std::io::Write::write_all(&mut std::io::stderr().lock(), line.as_bytes());
}

/// `eprintln!`, as one write ([`say_line`]).
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::cli::say_line(&format!($($arg)*))
    };
}

/// Why a program stopped early, in one line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Failure {
    /// The input is wrong (a file, a flag, a domain): exit status 2.
    Input(String),
    /// Something failed on valid input: exit status 1.
    Failed(String),
}

impl Failure {
    /// Bad input.
    pub fn input(msg: impl fmt::Display) -> Self {
        Self::Input(msg.to_string())
    }

    /// A failure on valid input.
    pub fn failed(msg: impl fmt::Display) -> Self {
        Self::Failed(msg.to_string())
    }

    /// The exit status: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input(_) => 2,
            Self::Failed(_) => 1,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Input(m) | Self::Failed(m) => f.write_str(m),
        }
    }
}

impl From<crate::FileError> for Failure {
    fn from(e: crate::FileError) -> Self {
        Self::Input(e.to_string())
    }
}

/// The exit status of `program` after `result`, with the error printed as
/// one line.
pub fn finish(program: &str, result: Result<(), Failure>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            say_line(&format!("{program}: {e}"));
            ExitCode::from(e.exit_code())
        }
    }
}
