//! `anisophong`: render a scene on the GPU, or with the CPU f64 reference.
mod cli;

use std::process::ExitCode;

use anisophong::scene::input::InputLimits;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "anisophong",
    version,
    about = "Anisotropic Phong shading on raw Vulkan"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// The largest mesh file read, in MiB (default 4096); a scene file is capped at 16 MiB.
    #[arg(long, global = true, value_parser = anisophong_samples::whole::<u64, 1, { i64::MAX }>)]
    max_mesh_mib: Option<u64>,
}

#[derive(Subcommand)]
enum Command {
    /// List every Vulkan device with the features and limits the engine uses, and what each
    /// mode needs of them.
    Devices(cli::devices::Args),
    /// Render a scene on the GPU.
    Render(cli::render::Args),
    /// Open a window and present the scene live (winit, a Vulkan swapchain). Keys: drag to
    /// orbit, wheel to zoom, M next mode, K / J double / halve K (or s), E next edge policy,
    /// G geometry / storage stage, A toggle --msaa 4, T toggle --taa, Esc quit. The title
    /// shows the mode, its options and the GPU ms from timestamps.
    View(cli::view::Args),
    /// Time every mode and sample count on one warm GPU scene (GPU timestamps and pipeline
    /// statistics): DIR/profile.csv, DIR/profile.json and DIR/profile.png.
    Profile(cli::profile::Args),
    /// The CPU f64 twin of a GPU mode (pixel centres, the same shading decisions): the oracle
    /// of the tests.
    Cpu(cli::cpu::Args),
    /// Ground truth: a supersampled f64 CPU render (N samples per pixel over a box or disk
    /// pixel filter, each a ray that finds its own triangle).
    Reference(cli::reference::Args),
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let limits = match cli.max_mesh_mib {
        Some(0) => {
            return Err(anisophong_samples::usage(anyhow::anyhow!(
                "--max-mesh-mib 0 is out of range; it must be at least 1"
            )))
        }
        Some(mib) => InputLimits {
            mesh_bytes: mib.saturating_mul(1 << 20),
            ..Default::default()
        },
        None => InputLimits::default(),
    };
    match cli.command {
        Command::Devices(args) => cli::devices::run(args, &limits),
        Command::Render(args) => cli::render::run(args, &limits),
        Command::View(args) => cli::view::run(args, &limits),
        Command::Profile(args) => cli::profile::run(args, &limits),
        Command::Cpu(args) => cli::cpu::run(args, &limits),
        Command::Reference(args) => cli::reference::run(args, &limits),
    }
}

fn main() -> ExitCode {
    // First, before any thread starts: a SIGINT, SIGTERM or SIGHUP removes the outputs
    // staged so far (no `.tmp` file is left beside them) and then ends the process.
    if let Err(e) = anisophong::output::remove_staged_outputs_on_signals() {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    anisophong::scene::input::quiet_panics();
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli: Cli = anisophong_samples::parse_command_line();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", anisophong_samples::cli_words(&e));
            match anisophong_samples::is_usage_error(&e) {
                true => ExitCode::from(anisophong_samples::USAGE_EXIT),
                false => ExitCode::FAILURE,
            }
        }
    }
}
