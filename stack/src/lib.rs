//! `pdp-stack`: a stack file (`stacks/*.toml`, [`file`]) checked before
//! anything starts ([`check`]), drawn as its process graph ([`graph`]),
//! launched and supervised ([`supervise`]) with its CPUs ([`placement`]);
//! and the domains running on this machine ([`ps`]).
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("pdp-stack-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join("bad.toml");
//! std::fs::write(&path, "[run]\nmode = \"wall\"\nrate_hz = 1000\nduration_s = 1.0\nspeed = 2\n").unwrap();
//! let err = pdp_stack::file::load(&path, &[]).unwrap_err().to_string();
//! assert!(err.contains("bad.toml:5:1: unknown field `speed`"), "{err}");
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

pub mod check;
pub mod file;
pub mod graph;
pub mod hosts;
mod os;
pub mod placement;
pub mod ps;
pub mod supervise;
