//! What the tests of several feedtrack crates share, so each is written once. A
//! dev-dependency only: no crate's build links it.
//!
//! - [`alloc`]: the counting global allocator behind every "allocates nothing" test
//!   (the control tick, the plant step, the real-time loop's thread).
//! - [`gauss`]: seeded Gaussian noise (the differentiator's tests and its noise study).
//! - [`console`]: starting `feedtrack serve` and reading its address and notice, and
//!   signing in with the notice's one-time code (the end-to-end tests and the load
//!   benchmark).
//! - [`signin`]: the sign-in exchange on a plain socket, under [`console`].
//! - [`sqlite_lock`]: another process holding a database (the recorder's stall test, the
//!   console's E-stop and deadline tests).

pub mod alloc;
pub mod console;
pub mod gauss;
pub mod signin;
pub mod sqlite_lock;
