//! The command line's dispatch: each subcommand of [`crate::args`] run.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;

use crate::args::*;
use crate::{experiment, simulate, stability};
use feedtrack_profile::Profile;

/// Parses the command line and runs the command; the process's exit code.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Serve(args) => serve(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Experiment {
            which: ExperimentKind::Paper(args),
        } => experiment::run_paper(&args),
        Command::Experiment {
            which: ExperimentKind::Stability(args),
        } => stability::run(&args),
        Command::Profile {
            action: ProfileAction::Check { file },
        } => check_profile(&file),
        Command::Profile {
            action: ProfileAction::Show { file, json },
        } => show_profile(&file, json),
        Command::Workspace(args) => workspace(&args),
        Command::Token { action } => token(action),
        Command::Node(args) => node(&args),
        Command::Cert(args) => cert(&args),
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
/// The log on stderr (`RUST_LOG`, default `info`), and beside it the count of the bus's
/// failed handshakes, which no `RUST_LOG` turns off.
fn init_logging() {
    use tracing_subscriber::prelude::*;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    tracing_subscriber::registry()
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                .with_filter(filter),
        )
        .with(feedtrack_bus::tls::HandshakeFailures.with_filter(
            tracing_subscriber::filter::filter_fn(feedtrack_bus::tls::is_handshake_failure),
        ))
        .init();
}

fn serve(args: &ServeArgs) -> anyhow::Result<()> {
    init_logging();
    let profile = match &args.profile {
        Some(path) => Profile::load(path)?,
        None => Profile::default_sim(),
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
        SimParkArg::Zenith => feedtrack_service::SimPark::Zenith,
        SimParkArg::PaperStart => feedtrack_service::SimPark::PaperStart,
    };
    let web_dir = args
        .web_dir
        .clone()
        .or_else(|| std::env::var_os("FEEDTRACK_WEB_DIR").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../web/dist")));
    runtime.block_on(feedtrack_service::serve(
        profile,
        feedtrack_service::ServeOptions {
            listen: args.listen,
            db: args.db.clone(),
            db_max_bytes: args.db_max_bytes,
            park,
            seed: args.sim_seed,
            stream_rate_hz: args.stream_rate_hz,
            web_dir,
            request_timeout: std::time::Duration::from_secs_f64(args.request_timeout_s),
            auth: args.auth == Switch::On,
            allowed_hosts: args.allowed_hosts.clone(),
            tls_proxy: args.tls_proxy,
            lease_timeout: std::time::Duration::from_secs_f64(args.lease_timeout_s),
            unauthenticated_per_s: args.unauthenticated_per_s,
            unauthenticated_burst: args.unauthenticated_burst,
            audit_keep: (args.audit_keep_days > 0)
                .then(|| std::time::Duration::from_secs(u64::from(args.audit_keep_days) * 86_400)),
            bus: args.bus.clone(),
            spawn_loop: feedtrack_bus::spawn_loop,
        },
    ))
}

fn cert(args: &CertArgs) -> anyhow::Result<()> {
    if args.console_hosts.is_empty() && args.nodes.is_empty() {
        anyhow::bail!("nothing to make: give --console-host HOST and/or --node NAME=ROLES");
    }
    let made = feedtrack_bus::tls::make(&args.dir, &args.console_hosts, &args.nodes)?;
    for (path, kept) in &made.files {
        println!(
            "{} {}",
            if *kept { "kept " } else { "wrote" },
            path.display()
        );
    }
    println!(
        "Each computer's profile names its own pair, relative to the profile's folder:\n\
         [network.tls]\nca_certificate = \"ca.pem\"\ncertificate = \"NAME.pem\"\n\
         private_key = \"NAME.key\"\nand its console_endpoint is quic/HOST:PORT. Keep ca.key off the \
         machine's computers: it makes identities."
    );
    Ok(())
}

fn node(args: &NodeArgs) -> anyhow::Result<()> {
    use feedtrack_bus::node::{NodeCounters, NodeOptions};
    use feedtrack_rt::realtime_thread::{CpuChoice, RealtimePolicy};
    init_logging();
    if !args.clock_skew_ms.is_finite() || args.clock_skew_ms.abs() > 3.6e6 {
        anyhow::bail!(
            "--clock-skew-ms: {} is not a skew of at most an hour",
            args.clock_skew_ms
        );
    }
    feedtrack_rt::wall_clock::set_clock_skew_ns((args.clock_skew_ms * 1e6).round() as i64);
    let profile = Profile::load(&args.profile)?;
    let park_cabin = match args.sim_park {
        SimParkArg::Zenith => None,
        SimParkArg::PaperStart => Some(feedtrack_service::paper_start_park(&profile)?),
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
    let roles = feedtrack_bus::node::roles_of(&args.kind);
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
    stop_on_signal(stop.clone())?;
    feedtrack_bus::node::run(
        &profile,
        NodeOptions {
            roles,
            laser: args.laser,
            bus_endpoint: args.bus.clone(),
            sim: feedtrack_rt::SimOptions {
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

/// Sets `stop` on SIGTERM or SIGINT, so the node ends in order. As a container's first
/// process it must: the kernel gives PID 1 no default action for SIGTERM, so `docker
/// stop` would otherwise wait out its grace period and kill it.
fn stop_on_signal(stop: std::sync::Arc<std::sync::atomic::AtomicBool>) -> anyhow::Result<()> {
    use tokio::signal::unix::{SignalKind, signal};
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .build()?;
    // The handlers are installed here, before the node starts, so no signal is missed.
    let (mut interrupt, mut terminate) = runtime.block_on(async {
        anyhow::Ok((
            signal(SignalKind::interrupt()).context("cannot handle SIGINT")?,
            signal(SignalKind::terminate()).context("cannot handle SIGTERM")?,
        ))
    })?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            runtime.block_on(async {
                tokio::select! {
                    _ = interrupt.recv() => {},
                    _ = terminate.recv() => {},
                }
            });
            eprintln!("feedtrack node: stopping");
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
            // A running node ends within a step and closes its session. One still waiting
            // for the console to answer its connection has nothing to close, and the
            // wait does not look at `stop`: it ends here.
            std::thread::sleep(std::time::Duration::from_secs(3));
            eprintln!("feedtrack node: stopped before the console answered");
            std::process::exit(0);
        })?;
    Ok(())
}

fn token(action: TokenAction) -> anyhow::Result<()> {
    use feedtrack_service::auth::{Tokens, open_db};
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(async {
        match action {
            TokenAction::Add { role, name, db } => {
                let tokens = Tokens::new(open_db(&db).await?);
                let role = feedtrack_service::auth::Role::from(role);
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
                // A console running on this database reloads its tokens from it every
                // RELOAD_INTERVAL: by the time this returns, it refuses the token and has
                // closed its streams.
                tokio::time::sleep(2 * feedtrack_service::auth::tokens::RELOAD_INTERVAL).await;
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
    let (y, m, d) = feedtrack_service::utc::civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// A profile that passes validation, from `file` or the built-in one.
fn valid_profile(file: Option<&std::path::Path>) -> anyhow::Result<Profile> {
    let profile = match file {
        Some(f) => Profile::load(f)?,
        None => Profile::default_sim(),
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
    let profile = Profile::load(file)?;
    // A layout that cannot be built is still shown, with why; other problems stop it.
    let config = profile.controller_config().with_context(|| {
        format!(
            "{} cannot be resolved (`feedtrack profile check`)",
            file.display()
        )
    })?;
    let machine = feedtrack_profile::machine::MachineView::of(&profile, &config);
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
    let map = write_workspace_map(
        &profile,
        &args.out,
        feedtrack_profile::workspace_map::Grid {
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

/// `feedtrack workspace`: computes the map with a progress bar and writes
/// `workspace.json` and `workspace.svg` into `out`, both or neither.
fn write_workspace_map(
    profile: &feedtrack_profile::Profile,
    out: &std::path::Path,
    grid: feedtrack_profile::workspace_map::Grid,
) -> anyhow::Result<feedtrack_profile::workspace_map::WorkspaceMap> {
    let config = profile.controller_config()?;
    let mut dir = feedtrack_sim::report::OutputDir::create(out)?;
    let bar = crate::simulate::progress_bar("workspace");
    let map = feedtrack_profile::workspace_map::compute(
        &profile.name,
        &profile.site(),
        &config,
        grid,
        |f| bar.set_position((f * 1000.0) as u64),
    )?;
    bar.finish_and_clear();
    let json = serde_json::to_vec_pretty(&map).context("workspace map as JSON")?;
    dir.write("workspace.json", &json)?;
    dir.write("workspace.svg", map.to_svg().as_bytes())?;
    dir.commit()?;
    Ok(map)
}

fn check_profile(file: &std::path::Path) -> anyhow::Result<()> {
    let profile = Profile::load(file)?;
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
