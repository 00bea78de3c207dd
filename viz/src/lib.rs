//! Live viewing of the rig in Rerun, as an extra subscriber that nobody waits for. It arrives with
//! the viz issue; until then this crate holds nothing.
