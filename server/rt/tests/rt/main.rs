//! The real-time loop's tests on the simulated drivers, in one test binary: each module
//! says what it shows. The counting allocator of [`alloc`] is this binary's global
//! allocator; it counts only on a loop thread that switches it on.

mod alloc;
mod common;
mod fault_scenarios;
mod lateness;
mod looping;
