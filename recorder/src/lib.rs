//! The recorder: every stream of a run, from the bus to Rerun (DESIGN.md,
//! Recorder). It is the only crate that links `rerun`; nothing real-time
//! does. The processes of the loop never wait for it: it reads its own deep
//! subscriber buffers, which overwrite their oldest samples if it falls
//! behind, and it counts what it lost.
//!
//! - [`batch`]: per-stream columns gathered between drains, and lost-sample counts.
//! - [`mechanism`]: the 2-D drawing of the paper's mechanisms.
//! - [`scene`]: entity paths, series styling, run metadata, the blueprint.
//! - [`stream`]: bus samples turned into Rerun columns and logged in batches.

pub mod batch;
pub mod mechanism;
pub mod scene;
pub mod stream;
