//! The streams of the bus and their keys.

use feedtrack_rt::drivers::Role;

/// A stream on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    /// Tracker → console: cabin poses.
    Cabin,
    /// Actuators → console: leg lengths read.
    Legs,
    /// Actuators → console: the drives' gains in force (every second and on change).
    GainsInForce,
    /// Winches → console: lengths held and tensions.
    Winches,
    /// Console → actuators: leg commands.
    LegCommands,
    /// Console → actuators: new drive gains.
    SetGains,
    /// Console → winches: cable commands.
    CableCommands,
    /// Console → nodes: pings.
    Ping,
    /// A node → console: the answer to a ping for one role.
    Pong(Role),
    /// A plant node → a tracker node: the simulated laser head's samples, when the
    /// plant node does not serve the tracker itself (`feedtrack node tracker --laser
    /// bus` bridges them).
    Laser,
}

impl Topic {
    /// The key below the prefix.
    pub fn key(self, prefix: &str) -> String {
        let tail = match self {
            Topic::Cabin => "tracker/cabin".to_string(),
            Topic::Legs => "actuators/legs".into(),
            Topic::GainsInForce => "actuators/gains".into(),
            Topic::Winches => "winches/state".into(),
            Topic::LegCommands => "actuators/command".into(),
            Topic::SetGains => "actuators/set-gains".into(),
            Topic::CableCommands => "winches/command".into(),
            Topic::Ping => "console/ping".into(),
            Topic::Pong(role) => format!("{role}/pong"),
            Topic::Laser => "sim/laser".into(),
        };
        format!("{prefix}/{tail}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stream_has_its_own_key_under_the_prefix() {
        let topics = [
            Topic::Cabin,
            Topic::Legs,
            Topic::GainsInForce,
            Topic::Winches,
            Topic::LegCommands,
            Topic::SetGains,
            Topic::CableCommands,
            Topic::Ping,
            Topic::Pong(Role::Tracker),
            Topic::Pong(Role::Actuators),
            Topic::Pong(Role::Winches),
            Topic::Laser,
        ];
        let keys: std::collections::HashSet<String> =
            topics.iter().map(|t| t.key("ft/a")).collect();
        assert_eq!(keys.len(), topics.len());
        assert!(keys.iter().all(|k| k.starts_with("ft/a/")));
        assert_eq!(Topic::Pong(Role::Winches).key("p"), "p/winches/pong");
    }
}
