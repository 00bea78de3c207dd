//! The examples of a user's controller on the bench's runner (`cargo build --examples`); this
//! library is empty: cargo wants a target in every package.
