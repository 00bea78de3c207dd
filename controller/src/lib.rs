//! The controller under test. Its modes (passive, open-loop sine, adaptive cancellation) arrive
//! with the controller issue; until then this crate holds nothing.
