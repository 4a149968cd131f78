//! PDP design for under-actuated plants (§3.2, §4.2): step 1 puts every
//! eigenvalue on the imaginary axis with a position feedback, step 2 drags
//! them into the left half plane with a delayed position feedback chosen by
//! eigenvalue sensitivity; the delay comes from the critical delays and the
//! rightmost-root locus (Fig. 6).

pub mod design;
pub mod noise_optimal;
pub mod optimize;
pub mod sensitivity;
pub mod step1;
