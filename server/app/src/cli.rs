//! The command line: argument definitions and dispatch.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::sim::PredictorKindName;
use crate::{experiment, profile, simulate};

#[derive(Parser)]
#[command(
    name = "feedtrack",
    version,
    about = "Feed pointing for a cable-driven radio telescope: simulate, experiment, check profiles"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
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
}

/// Options of `feedtrack node`.
#[derive(Args, Debug, Clone)]
pub struct NodeArgs {
    /// What this computer serves: one device or several (`actuators winches`), or all
    /// three from one simulated plant (`plant`).
    #[arg(value_enum, required = true, num_args = 1..)]
    pub kind: Vec<crate::net::node::NodeKind>,
    /// Where a tracker's cabin samples come from: the node's own copy of the simulated
    /// plant, or the laser head of a plant node on the bus that does not serve the
    /// tracker (so the tracker node can stop and come back while the plant goes on).
    #[arg(long, value_enum, default_value_t = crate::net::node::Laser::Plant)]
    pub laser: crate::net::node::Laser,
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
    crate::profile::check_endpoint(s).map(|()| s.to_string())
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

impl From<RoleArg> for crate::service::auth::Role {
    fn from(r: RoleArg) -> Self {
        use crate::service::auth::Role;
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
    /// Seconds an API request may take to arrive and be answered (0.1–600); the live
    /// stream and CSV downloads are not cut off.
    #[arg(long, default_value_t = crate::service::DEFAULT_REQUEST_TIMEOUT.as_secs_f64(), value_parser = parse_request_timeout)]
    pub request_timeout_s: f64,
    /// Bearer-token authentication; `off` is refused unless --listen is a loopback address.
    #[arg(long, value_enum, default_value_t = Switch::On)]
    pub auth: Switch,
    /// A TLS-terminating reverse proxy is in front (README: "Behind a TLS proxy"):
    /// silences the warning for a non-loopback --listen.
    #[arg(long)]
    pub tls_proxy: bool,
    /// Seconds the command lease lasts without a request from its holder.
    #[arg(long, default_value_t = 120.0, value_parser = parse_lease_timeout)]
    pub lease_timeout_s: f64,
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

#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub track: TrackArgs,
    /// Cabin predictor; default: the profile's `control.predictor`.
    #[arg(long, value_enum)]
    pub predictor: Option<PredictorArg>,
    /// AIPID supervisor; default: the profile's `supervisor.enabled`.
    #[arg(long, value_enum)]
    pub supervisor: Option<Switch>,
    /// Output folder for report.json, telemetry.csv and the plots.
    #[arg(long)]
    pub out: PathBuf,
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
}

/// Parses the command line and runs the command; the process's exit code.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Serve(args) => serve(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Experiment {
            which: ExperimentKind::Paper(args),
        } => experiment::run_paper(&args),
        Command::Profile {
            action: ProfileAction::Check { file },
        } => check_profile(&file),
        Command::Profile {
            action: ProfileAction::Show { file, json },
        } => show_profile(&file, json),
        Command::Workspace(args) => workspace(&args),
        Command::Token { action } => token(action),
        Command::Node(args) => node(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<simulate::RunFaulted>() => {
            eprintln!("error: {e}");
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Log lines on stderr, `info` and up unless `RUST_LOG` says otherwise.
fn init_logging() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
}

fn serve(args: &ServeArgs) -> anyhow::Result<()> {
    init_logging();
    let profile = match &args.profile {
        Some(path) => profile::Profile::load(path)?,
        None => profile::Profile::default_sim(),
    };
    let problems = profile.problems();
    if let Some(first) = problems.first() {
        anyhow::bail!(
            "profile {:?} is invalid ({} problem(s); `feedtrack profile check` lists them): {first}",
            profile.name,
            problems.len()
        );
    }
    let runtime = tokio::runtime::Runtime::new()?;
    let park = match args.sim_park {
        SimParkArg::Zenith => crate::service::SimPark::Zenith,
        SimParkArg::PaperStart => crate::service::SimPark::PaperStart,
    };
    let web_dir = args
        .web_dir
        .clone()
        .or_else(|| std::env::var_os("FEEDTRACK_WEB_DIR").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../web/dist")));
    runtime.block_on(crate::service::serve(
        profile,
        crate::service::ServeOptions {
            listen: args.listen,
            db: args.db.clone(),
            db_max_bytes: args.db_max_bytes,
            park,
            seed: args.sim_seed,
            stream_rate_hz: args.stream_rate_hz,
            web_dir,
            request_timeout: std::time::Duration::from_secs_f64(args.request_timeout_s),
            auth: args.auth == Switch::On,
            tls_proxy: args.tls_proxy,
            lease_timeout: std::time::Duration::from_secs_f64(args.lease_timeout_s),
            bus: args.bus.clone(),
        },
    ))
}

fn node(args: &NodeArgs) -> anyhow::Result<()> {
    use crate::net::node::{NodeCounters, NodeOptions};
    use crate::rt::realtime_thread::{CpuChoice, RealtimePolicy};
    init_logging();
    if !args.clock_skew_ms.is_finite() || args.clock_skew_ms.abs() > 3.6e6 {
        anyhow::bail!(
            "--clock-skew-ms: {} is not a skew of at most an hour",
            args.clock_skew_ms
        );
    }
    crate::net::bus::set_clock_skew_ns((args.clock_skew_ms * 1e6).round() as i64);
    let profile = profile::Profile::load(&args.profile)?;
    let park_cabin = match args.sim_park {
        SimParkArg::Zenith => None,
        SimParkArg::PaperStart => Some(crate::service::paper_start_park(&profile)?),
    };
    let policy = match args.realtime {
        // Below the console's loop (80), not pinned: nodes may share a computer with the
        // console and with each other. A short spin: a simulated device steps at the
        // period, and a late step is no worse than a late sample.
        Switch::On => RealtimePolicy {
            fifo_priority: Some(70),
            cpu: CpuChoice::Any,
            spin_s: 50e-6,
        },
        Switch::Off => RealtimePolicy {
            spin_s: 50e-6,
            ..RealtimePolicy::ordinary()
        },
    };
    let endpoint = args
        .bus
        .clone()
        .or_else(|| profile.network.as_ref().map(|n| n.console_endpoint.clone()));
    let roles = crate::net::node::roles_of(&args.kind);
    let names: Vec<&str> = roles.iter().map(|r| r.name()).collect();
    eprintln!(
        "feedtrack node: serving {} to the console at {} (profile {:?}, seed {}, laser {:?})",
        names.join(", "),
        endpoint.as_deref().unwrap_or("(no [network] section)"),
        profile.name,
        args.sim_seed,
        args.laser,
    );
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    crate::net::node::run(
        &profile,
        NodeOptions {
            roles,
            laser: args.laser,
            bus_endpoint: args.bus.clone(),
            sim: crate::rt::SimOptions {
                seed: args.sim_seed,
                park_cabin,
                ..Default::default()
            },
            policy,
            gains_report_ticks: 1000,
        },
        stop,
        std::sync::Arc::new(NodeCounters::default()),
    )
}

fn token(action: TokenAction) -> anyhow::Result<()> {
    use crate::service::auth::{Tokens, open_db};
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(async {
        match action {
            TokenAction::Add { role, name, db } => {
                let tokens = Tokens::new(open_db(&db).await?);
                let role = crate::service::auth::Role::from(role);
                let text = tokens.add(&name, role).await?;
                eprintln!(
                    "token {name:?} ({}) made; it is shown only now. Sign in at http://ADDRESS/#token=… or send `Authorization: Bearer …`:",
                    role.name()
                );
                println!("{text}");
            }
            TokenAction::List { db } => {
                let tokens = Tokens::new(open_db(&db).await?);
                println!("{:<24} {:<8} {:<20} {:<20} revoked", "name", "role", "created (UTC)", "last used (UTC)");
                for t in tokens.list().await? {
                    println!(
                        "{:<24} {:<8} {:<20} {:<20} {}",
                        t.name,
                        t.role,
                        utc(Some(t.created_at_ms)),
                        utc(t.last_used_at_ms),
                        utc(t.revoked_at_ms)
                    );
                }
            }
            TokenAction::Revoke { name, db } => {
                let tokens = Tokens::new(open_db(&db).await?);
                tokens.revoke(&name).await?;
                println!("token {name:?} revoked");
            }
        }
        Ok(())
    })
}

/// Unix ms as `YYYY-MM-DD hh:mm:ss`, UTC; `-` for none.
fn utc(ms: Option<i64>) -> String {
    let Some(ms) = ms else { return "-".into() };
    let secs = ms.div_euclid(1000);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, m, d) = crate::utc::civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// A profile that passes validation, from `file` or the built-in one.
fn valid_profile(file: Option<&std::path::Path>) -> anyhow::Result<profile::Profile> {
    let profile = match file {
        Some(f) => profile::Profile::load(f)?,
        None => profile::Profile::default_sim(),
    };
    let problems = profile.problems();
    if let Some(first) = problems.first() {
        anyhow::bail!(
            "the profile has {} problem(s), the first: {first} (`feedtrack profile check` lists them)",
            problems.len()
        );
    }
    Ok(profile)
}

fn show_profile(file: &std::path::Path, json: bool) -> anyhow::Result<()> {
    let profile = profile::Profile::load(file)?;
    // A layout that cannot be built is still shown, with why; other problems stop it.
    let config = profile.controller_config().with_context(|| {
        format!(
            "{} cannot be resolved (`feedtrack profile check`)",
            file.display()
        )
    })?;
    let machine = crate::machine::MachineView::of(&profile, &config);
    if json {
        println!("{}", serde_json::to_string_pretty(&machine)?);
    } else {
        print!("{}", machine.to_text());
    }
    Ok(())
}

fn workspace(args: &WorkspaceArgs) -> anyhow::Result<()> {
    let profile = valid_profile(args.profile.as_deref())?;
    let began = std::time::Instant::now();
    let map = crate::workspace_map::run(
        &profile,
        &args.out,
        crate::workspace_map::Grid {
            zenith_step_deg: args.zenith_step_deg,
            azimuth_step_deg: args.azimuth_step_deg,
        },
    )?;
    println!(
        "{}: {} of {} points feasible out to {:.0} deg from the zenith ({:.1} s); workspace.json and workspace.svg",
        args.out.display(),
        map.feasible_points,
        map.points.len(),
        map.max_zenith_deg,
        began.elapsed().as_secs_f64()
    );
    Ok(())
}

fn check_profile(file: &std::path::Path) -> anyhow::Result<()> {
    let profile = profile::Profile::load(file)?;
    let problems = profile.problems();
    if problems.is_empty() {
        println!("{}: profile {:?} is valid", file.display(), profile.name);
        return Ok(());
    }
    for p in &problems {
        eprintln!("{}: {p}", file.display());
    }
    anyhow::bail!("{} problem(s) in {}", problems.len(), file.display())
}
