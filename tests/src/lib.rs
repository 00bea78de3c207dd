//! The HIL test bench: the `hil` launcher and the integration tests that start the real plant
//! and controller processes. The launcher arrives with the bridge issue.
