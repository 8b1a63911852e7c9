//! `feedtrack`: the operator console and real-time controller of the feed of a radio
//! telescope, and its batch simulator.

fn main() -> std::process::ExitCode {
    feedtrack::cli::run()
}
