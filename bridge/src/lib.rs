//! `pdp-bridge`: the hop between hosts. One bridge runs on each host of a
//! stack across hosts (the plant's and the controller's); each joins its
//! host's domain like any process and carries the two streams that cross,
//! the sensor samples and the commands, over zenoh, re-publishing them on
//! the other host's iceoryx2 bus. The processes do not change: to the plant
//! the bridge is the controller, to the controller it is the clock.
//!
//! - [`frame`]: a message on the network, field by field.
//! - [`ready`]: the keys of a domain, and the tokens that say a side is ready.
//! - [`link`]: the zenoh session and the two directions' loops.
//! - [`sides`]: each side's start-up and run.

pub mod frame;
pub mod link;
pub mod ready;
pub mod sides;
