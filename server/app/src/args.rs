//! The command line's arguments: every subcommand's flags, their defaults and how
//! each value is parsed and refused. [`crate::cli`] dispatches them.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use feedtrack_sim::PredictorKindName;

#[derive(Parser)]
#[command(
    name = "feedtrack",
    version,
    about = "Feed pointing for a cable-driven radio telescope: simulate, experiment, check profiles"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Start the console service (REST under /api/v1) on a hardware profile.
    Serve(ServeArgs),
    /// Run one observation on the simulated plant as fast as the CPU allows.
    Simulate(SimulateArgs),
    /// Run the paper's comparisons on the same seeded plant.
    Experiment {
        #[command(subcommand)]
        which: ExperimentKind,
    },
    /// Hardware profiles.
    Profile {
        #[command(subcommand)]
        action: ProfileAction,
    },
    /// Map where on the focal surface the feed can be held, and what limits it.
    Workspace(WorkspaceArgs),
    /// Access tokens for the console (stored hashed in the run database).
    Token {
        #[command(subcommand)]
        action: TokenAction,
    },
    /// Run a device computer: one role (or the whole plant) on the device bus.
    Node(NodeArgs),
    /// Make the device bus's TLS identities: its authority, the console's, each node's.
    Cert(CertArgs),
}

/// Options of `feedtrack cert`.
#[derive(Args, Debug, Clone)]
pub struct CertArgs {
    /// The folder of the machine's identities (made if absent). An authority already
    /// there (`ca.pem`, `ca.key`) signs the new ones; no existing file is overwritten.
    #[arg(long)]
    pub dir: PathBuf,
    /// A name or address the nodes reach the console by (repeatable); makes
    /// `console.pem` and `console.key`, valid for these.
    #[arg(long = "console-host")]
    pub console_hosts: Vec<String>,
    /// A node's identity, NAME=ROLES (repeatable): `NAME.pem` and `NAME.key`, whose
    /// certificate grants ROLES, comma-separated (`tracker`, `actuators,winches`) or
    /// `plant` for all three.
    #[arg(long = "node", value_parser = parse_node_identity)]
    pub nodes: Vec<(String, Vec<feedtrack_rt::drivers::Role>)>,
}

fn parse_node_identity(s: &str) -> Result<(String, Vec<feedtrack_rt::drivers::Role>), String> {
    use feedtrack_rt::drivers::Role;
    let (name, roles) = s.split_once('=').ok_or_else(|| {
        format!("{s:?}: expected NAME=ROLES, e.g. plant=plant or drives=actuators,winches")
    })?;
    let name_ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        && !["ca", "console"].contains(&name);
    if !name_ok {
        return Err(format!(
            "{name:?}: a node's file name is letters, digits, '-' and '_' (not ca or console)"
        ));
    }
    let mut granted = Vec::new();
    for word in roles.split(',') {
        match word {
            "plant" => granted.extend(Role::ALL),
            _ => granted.push(
                Role::ALL
                    .into_iter()
                    .find(|r| r.name() == word)
                    .ok_or_else(|| {
                        format!("{word:?}: expected tracker, actuators, winches or plant")
                    })?,
            ),
        }
    }
    granted.sort_by_key(|r| *r as usize);
    granted.dedup();
    Ok((name.to_string(), granted))
}

/// Options of `feedtrack node`.
#[derive(Args, Debug, Clone)]
pub struct NodeArgs {
    /// What this computer serves: one device or several (`actuators winches`), or all
    /// three from one simulated plant (`plant`).
    #[arg(value_enum, required = true, num_args = 1..)]
    pub kind: Vec<feedtrack_bus::node::NodeKind>,
    /// Where a tracker's cabin samples come from: the node's own copy of the simulated
    /// plant, or the laser head of a plant node on the bus that does not serve the
    /// tracker (so the tracker node can stop and come back while the plant goes on).
    #[arg(long, value_enum, default_value_t = feedtrack_bus::node::Laser::Plant)]
    pub laser: feedtrack_bus::node::Laser,
    /// Hardware profile with a [network] section (and [sim] for the simulated devices).
    #[arg(long)]
    pub profile: PathBuf,
    /// The console's bus endpoint (e.g. tcp/10.0.0.1:7447), in place of the profile's.
    #[arg(long, value_parser = parse_endpoint)]
    pub bus: Option<String>,
    /// Seed of the simulated plant (the console's `--sim-seed` for the same machine).
    #[arg(long, default_value_t = 1)]
    pub sim_seed: u64,
    /// Where the simulated cabin hangs at start-up.
    #[arg(long, value_enum, default_value_t = SimParkArg::Zenith)]
    pub sim_park: SimParkArg,
    /// SCHED_FIFO and pinning for the plant thread where permitted (`off`: normal
    /// scheduling, e.g. several nodes on one small machine).
    #[arg(long, value_enum, default_value_t = Switch::On)]
    pub realtime: Switch,
    /// Adds this much to every clock reading the node sends, ms: a drill of an
    /// unsynchronised clock, which the console's offset estimate must absorb.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub clock_skew_ms: f64,
}

fn parse_endpoint(s: &str) -> Result<String, String> {
    feedtrack_profile::check_endpoint(s).map(|()| s.to_string())
}

/// A console role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RoleArg {
    /// Reads everything, may E-stop.
    Viewer,
    /// Also observations, gains, stop, fault reset (with the command lease).
    Operator,
    /// Also profile changes, fault injection, deleting runs, the audit log.
    Admin,
}

impl From<RoleArg> for feedtrack_service::auth::Role {
    fn from(r: RoleArg) -> Self {
        use feedtrack_service::auth::Role;
        match r {
            RoleArg::Viewer => Role::Viewer,
            RoleArg::Operator => Role::Operator,
            RoleArg::Admin => Role::Admin,
        }
    }
}

#[derive(Subcommand)]
pub enum TokenAction {
    /// Make a token and print it (once: only its hash is kept).
    Add {
        /// What it may do.
        #[arg(long, value_enum)]
        role: RoleArg,
        /// A name for it, unique (1–64 letters, digits, `-_.@`): it appears in the audit log.
        #[arg(long)]
        name: String,
        /// The run database (SQLite) the service uses.
        #[arg(long, default_value = "feedtrack.db")]
        db: PathBuf,
    },
    /// List the tokens (names, roles, dates; never the tokens themselves).
    List {
        /// The run database (SQLite) the service uses.
        #[arg(long, default_value = "feedtrack.db")]
        db: PathBuf,
    },
    /// Revoke a token: refused from its next request on.
    Revoke {
        /// The token's name.
        name: String,
        /// The run database (SQLite) the service uses.
        #[arg(long, default_value = "feedtrack.db")]
        db: PathBuf,
    },
}

/// Options of `feedtrack serve`.
#[derive(Args, Debug, Clone)]
pub struct ServeArgs {
    /// Hardware profile (TOML); default: the built-in simulated 50 m model.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Address to listen on; port 0 picks a free one (the address is printed).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub listen: std::net::SocketAddr,
    /// The run database (SQLite); created if missing.
    #[arg(long, default_value = "feedtrack.db")]
    pub db: PathBuf,
    /// The device bus endpoint the console listens on (e.g. tcp/0.0.0.0:7447), in
    /// place of the profile's `[network] console_endpoint` (`zenoh` drivers).
    #[arg(long, value_parser = parse_endpoint)]
    pub bus: Option<String>,
    /// Largest size of the run database, bytes (default: the disk's): when it is full
    /// the recorder loses chunks, counts them and raises `recorder_write_failed`.
    #[arg(long)]
    pub db_max_bytes: Option<u64>,
    /// Where the simulated cabin hangs at start-up: under the zenith, or at the start of
    /// the paper's track (its observation then starts without an approach).
    #[arg(long, value_enum, default_value_t = SimParkArg::Zenith)]
    pub sim_park: SimParkArg,
    /// Seed of the simulated plant's noise sources.
    #[arg(long, default_value_t = 1)]
    pub sim_seed: u64,
    /// Status snapshots per second on the WebSocket stream (1–200).
    #[arg(long, default_value_t = 30.0, value_parser = parse_stream_rate)]
    pub stream_rate_hz: f64,
    /// The built dashboard (`web/dist`); default: `$FEEDTRACK_WEB_DIR`, else `web/dist`
    /// of the source tree this binary was built from.
    #[arg(long)]
    pub web_dir: Option<PathBuf>,
    /// Seconds an API request may take to arrive and be answered (0.1–600): a command
    /// whose body has not arrived by then is a 408 that did nothing, one still at work is
    /// answered 202 and goes on (`GET /requests/{id}`); the live stream and CSV
    /// downloads are not cut off.
    #[arg(long, default_value_t = feedtrack_service::DEFAULT_REQUEST_TIMEOUT.as_secs_f64(), value_parser = parse_request_timeout)]
    pub request_timeout_s: f64,
    /// Bearer-token authentication; `off` is refused unless --listen is a loopback address.
    #[arg(long, value_enum, default_value_t = Switch::On)]
    pub auth: Switch,
    /// A host name (or address) the console is reached by, besides localhost, 127.0.0.1,
    /// [::1] and the host of --listen; repeatable. A request with any other `Host` is
    /// refused (421), so a web page cannot reach the console by a name of its own (DNS
    /// rebinding).
    #[arg(long = "allowed-host", value_name = "NAME", value_parser = feedtrack_service::host::parse_name)]
    pub allowed_hosts: Vec<String>,
    /// A TLS-terminating reverse proxy is in front (README: "Behind a TLS proxy"):
    /// silences the warning for a non-loopback --listen.
    #[arg(long)]
    pub tls_proxy: bool,
    /// Seconds the command lease lasts without a request from its holder.
    #[arg(long, default_value_t = 120.0, value_parser = parse_lease_timeout)]
    pub lease_timeout_s: f64,
    /// Requests without a valid token (none, unknown, revoked) let through per second,
    /// shared by all such callers (0–1000); past it they are answered 429, counted in
    /// /metrics and summarised in one audit row per 10 s instead of one row each.
    #[arg(long, default_value_t = feedtrack_service::auth::limit::DEFAULT_PER_S, value_parser = parse_unauthenticated_rate)]
    pub unauthenticated_per_s: f64,
    /// How many requests without a valid token may come at once before the rate applies
    /// (1–10000).
    #[arg(long, default_value_t = feedtrack_service::auth::limit::DEFAULT_BURST, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub unauthenticated_burst: u32,
    /// Days the audit log keeps a row (0: for ever); older rows are deleted at start and
    /// every hour.
    #[arg(long, default_value_t = 365)]
    pub audit_keep_days: u32,
}

fn parse_unauthenticated_rate(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if (0.0..=1000.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is outside 0–1000 a second"))
    }
}

fn parse_request_timeout(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if (0.1..=600.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is outside 0.1–600 s"))
    }
}

fn parse_lease_timeout(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if (1.0..=86_400.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is outside 1–86400 s"))
    }
}

fn parse_stream_rate(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if (1.0..=200.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is outside 1–200 snapshots per second"))
    }
}

/// Where the simulated cabin starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SimParkArg {
    /// Under a source at the zenith.
    Zenith,
    /// At the start of the paper's track.
    PaperStart,
}

#[derive(Subcommand)]
pub enum ExperimentKind {
    /// Full system, supervisor off, prediction off, finite-difference predictor.
    Paper(ExperimentArgs),
    /// The cabin's modes along the track, loop open and closed: frequencies and damping
    /// ratios identified from the twin's responses to small kicks.
    Stability(StabilityArgs),
}

#[derive(Subcommand)]
pub enum ProfileAction {
    /// Validate a profile and print every problem with its key path.
    Check {
        /// The profile file (TOML).
        file: PathBuf,
    },
    /// Print the resolved machine: every joint and attachment, the pairing, the home
    /// leg, the limits and the layout's margins over its task space.
    Show {
        /// The profile file (TOML).
        file: PathBuf,
        /// As JSON (the same document as `GET /api/v1/machine`).
        #[arg(long)]
        json: bool,
    },
}

/// Options of `feedtrack workspace`.
#[derive(Args, Debug, Clone)]
pub struct WorkspaceArgs {
    /// Hardware profile (default: the built-in simulated 50 m model).
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Output folder for workspace.json and workspace.svg.
    #[arg(long)]
    pub out: PathBuf,
    /// Zenith angle between rings of the grid, deg.
    #[arg(long, default_value_t = 1.0, value_parser = parse_positive)]
    pub zenith_step_deg: f64,
    /// Azimuth between points of a ring, deg.
    #[arg(long, default_value_t = 5.0, value_parser = parse_positive)]
    pub azimuth_step_deg: f64,
}

fn parse_positive(s: &str) -> Result<f64, String> {
    let v = parse_finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be positive, got {v}"))
    }
}

/// On or off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Switch {
    On,
    Off,
}

/// The cabin predictor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PredictorArg {
    Paper,
    FiniteDifference,
    None,
    Kalman,
}

impl From<PredictorArg> for PredictorKindName {
    fn from(p: PredictorArg) -> Self {
        match p {
            PredictorArg::Paper => PredictorKindName::Paper,
            PredictorArg::FiniteDifference => PredictorKindName::FiniteDifference,
            PredictorArg::None => PredictorKindName::None,
            PredictorArg::Kalman => PredictorKindName::Kalman,
        }
    }
}

/// A feed speed in mm/s, or the sidereal rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FeedSpeed {
    /// A speed along the focal surface, mm/s.
    MmPerS(f64),
    /// The sidereal rate.
    Sidereal,
}

fn parse_feed_speed(s: &str) -> Result<FeedSpeed, String> {
    if s.eq_ignore_ascii_case("sidereal") {
        return Ok(FeedSpeed::Sidereal);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(FeedSpeed::MmPerS(v)),
        _ => Err(format!(
            "expected a positive speed in mm/s or `sidereal`, got {s:?}"
        )),
    }
}

fn parse_finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("expected a finite number, got {s:?}")),
    }
}

fn parse_non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a non-negative number, got {s:?}")),
    }
}

/// The plant and track options shared by `simulate` and `experiment`.
#[derive(Args, Debug, Clone)]
pub struct TrackArgs {
    /// Hardware profile (TOML); default: the built-in simulated 50 m model.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Source declination [deg].
    #[arg(long, default_value_t = 30.0, value_parser = parse_finite, allow_negative_numbers = true)]
    pub declination_deg: f64,
    /// Hour angle at the start [deg], positive west.
    #[arg(long, default_value_t = -8.0, value_parser = parse_finite, allow_negative_numbers = true)]
    pub hour_angle_start_deg: f64,
    /// Hour angle at the end [deg].
    #[arg(long, default_value_t = 8.0, value_parser = parse_finite, allow_negative_numbers = true)]
    pub hour_angle_end_deg: f64,
    /// Feed speed along the focal surface [mm/s], or `sidereal`.
    #[arg(long, default_value = "5", value_parser = parse_feed_speed, allow_negative_numbers = true)]
    pub feed_speed_mm_s: FeedSpeed,
    /// Mean wind speed [m/s]; default: the profile's `sim.wind.mean_speed_m_s`.
    #[arg(long, value_parser = parse_non_negative, allow_negative_numbers = true)]
    pub wind_m_s: Option<f64>,
    /// Seed of the plant's noise sources.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Time the loop runs at the track's start before the clock starts [s].
    #[arg(long, default_value_t = 5.0, value_parser = parse_non_negative, allow_negative_numbers = true)]
    pub settle_s: f64,
}

/// An observing mode of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// A declination over an hour-angle range (`--declination-deg`, `--hour-angle-*`).
    HourAngle,
    /// Follow a source from `--start-utc` for `--duration-s`.
    Track,
    /// Hold the feed where the source is at `--drift-utc` (default: the middle) from
    /// `--start-utc` for `--duration-s`, the sky drifting through the beam.
    Drift,
    /// Follow a source and a position offset from it in turn (`--offset-ra-arcmin`,
    /// `--offset-dec-arcmin`, `--on-s`, `--off-s`, `--slew-s`, `--cycles`) from
    /// `--start-utc`.
    OnOff,
    /// Map about a source on the fly: rows of `--row-length-arcmin` along `--scan-axis`,
    /// `--rows` of them `--row-spacing-arcmin` apart, scanned at `--scan-speed-arcmin-s`
    /// back and forth with `--turnaround-s`, from `--start-utc`.
    Otf,
}

/// The axis an `otf` map's rows run along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScanAxisArg {
    /// Rows along right ascension, spaced in declination.
    Ra,
    /// Rows along declination, spaced in right ascension.
    Dec,
}

#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub track: TrackArgs,
    /// Observing mode.
    #[arg(long, value_enum, default_value_t = ModeArg::HourAngle)]
    pub mode: ModeArg,
    /// Source by catalogue name (`--mode track|drift|on-off|otf`), e.g. "3C 286", instead of
    /// `--ra-deg` and `--dec-deg`.
    #[arg(long)]
    pub source: Option<String>,
    /// Source ICRS right ascension at J2000.0 [deg] (`--mode track|drift|on-off|otf`).
    #[arg(long, value_parser = parse_finite, allow_negative_numbers = true)]
    pub ra_deg: Option<f64>,
    /// Source ICRS declination at J2000.0 [deg] (`--mode track|drift|on-off|otf`).
    #[arg(long, value_parser = parse_finite, allow_negative_numbers = true)]
    pub dec_deg: Option<f64>,
    /// Track time 0, ISO 8601 UTC such as 2026-04-01T16:00:00Z, or `now`
    /// (`--mode track|drift|on-off|otf`).
    #[arg(long)]
    pub start_utc: Option<String>,
    /// How long [s] (`--mode track|drift`).
    #[arg(long, value_parser = parse_positive)]
    pub duration_s: Option<f64>,
    /// When the source is where the feed is held, ISO 8601 UTC (`--mode drift`; default:
    /// the middle of the hold).
    #[arg(long)]
    pub drift_utc: Option<String>,
    /// The off position's offset in right ascension on the sky, Δα·cos δ [arcmin],
    /// positive east (`--mode on-off`).
    #[arg(long, value_parser = parse_finite, allow_negative_numbers = true)]
    pub offset_ra_arcmin: Option<f64>,
    /// The off position's offset in declination [arcmin], positive north (`--mode on-off`).
    #[arg(long, value_parser = parse_finite, allow_negative_numbers = true)]
    pub offset_dec_arcmin: Option<f64>,
    /// Time on the source per cycle [s] (`--mode on-off`).
    #[arg(long, value_parser = parse_positive)]
    pub on_s: Option<f64>,
    /// Time on the off position per cycle [s] (`--mode on-off`).
    #[arg(long, value_parser = parse_positive)]
    pub off_s: Option<f64>,
    /// Time of each move between them [s] (`--mode on-off`).
    #[arg(long, default_value_t = 10.0, value_parser = parse_positive)]
    pub slew_s: f64,
    /// On-off cycles: on, move, off, move back (`--mode on-off`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub cycles: Option<u32>,
    /// The axis the map's rows run along (`--mode otf`).
    #[arg(long, value_enum)]
    pub scan_axis: Option<ScanAxisArg>,
    /// Length of each row on the sky [arcmin] (`--mode otf`).
    #[arg(long, value_parser = parse_positive)]
    pub row_length_arcmin: Option<f64>,
    /// Rows of the map (`--mode otf`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub rows: Option<u32>,
    /// Distance between neighbouring rows on the sky [arcmin] (`--mode otf`; default 0,
    /// for one row).
    #[arg(long, value_parser = parse_non_negative, allow_negative_numbers = true)]
    pub row_spacing_arcmin: Option<f64>,
    /// Speed along a row on the sky [arcmin/s] (`--mode otf`).
    #[arg(long, value_parser = parse_positive)]
    pub scan_speed_arcmin_s: Option<f64>,
    /// Time of the run-up, of each turnaround and of the run-out [s] (`--mode otf`).
    #[arg(long, default_value_t = 10.0, value_parser = parse_positive)]
    pub turnaround_s: f64,
    /// UT1 − UTC [s] from IERS Bulletin A (`--mode track|drift|on-off|otf`).
    #[arg(long, default_value_t = 0.0, value_parser = parse_finite, allow_negative_numbers = true)]
    pub ut1_minus_utc_s: f64,
    /// Cabin predictor; default: the profile's `control.predictor`.
    #[arg(long, value_enum)]
    pub predictor: Option<PredictorArg>,
    /// AIPID supervisor; default: the profile's `supervisor.enabled`.
    #[arg(long, value_enum)]
    pub supervisor: Option<Switch>,
    /// Output folder for report.json, the telemetry (telemetry.csv or
    /// telemetry.parquet) and the plots.
    #[arg(long)]
    pub out: PathBuf,
    /// The telemetry file's format: csv (telemetry.csv) or parquet (telemetry.parquet,
    /// the same columns, unknown values null).
    #[arg(long, value_enum, default_value_t = FormatArg::Csv)]
    pub format: FormatArg,
}

/// The telemetry file's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    Csv,
    Parquet,
}

impl From<FormatArg> for feedtrack_sim::telemetry_file::Format {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Csv => Self::Csv,
            FormatArg::Parquet => Self::Parquet,
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct StabilityArgs {
    #[command(flatten)]
    pub track: TrackArgs,
    /// Output folder for stability.md, stability.json, stability.svg and timing.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Points along the track, 1 to 200: evenly spaced in hour angle from its start to
    /// the last one whose response still fits on the track (a window and 1 s before its
    /// end).
    #[arg(long, default_value_t = 9)]
    pub points: usize,
    /// How long each response to a kick is followed [s].
    #[arg(long, default_value_t = 4.0, value_parser = parse_window)]
    pub window_s: f64,
    /// Cabin predictor; default: the profile's `control.predictor`.
    #[arg(long, value_enum)]
    pub predictor: Option<PredictorArg>,
    /// AIPID supervisor; default: the profile's `supervisor.enabled`.
    #[arg(long, value_enum)]
    pub supervisor: Option<Switch>,
}

/// A response window: 1 to 30 s (shorter cannot tell a 1 Hz mode's damping, longer
/// only costs).
fn parse_window(s: &str) -> Result<f64, String> {
    let v = parse_finite(s)?;
    if (1.0..=30.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("must be 1 to 30 s, got {v}"))
    }
}

#[derive(Args, Debug, Clone)]
pub struct ExperimentArgs {
    #[command(flatten)]
    pub track: TrackArgs,
    /// Output folder for results.md, results.json and the figures.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write each variant's telemetry.csv (about 1 GB per variant on the paper's track).
    #[arg(long)]
    pub telemetry: bool,
    /// Variants run at once, one per thread (default: the machine's cores). Each is
    /// seeded alike, so the results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub jobs: Option<u32>,
}
