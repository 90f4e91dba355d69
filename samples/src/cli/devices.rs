//! List every Vulkan device with the features and limits the engine uses, and what each
//! mode needs of them.
use super::*;

/// The flags of `anisophong devices`.
#[derive(clap::Args)]
pub struct Args {
    /// Also write the list as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

pub fn run(Args { json }: Args, _limits: &InputLimits) -> anyhow::Result<()> {
    check_outputs(&[("--json", &json)])?;
    let reports = anisophong::render::survey()?;
    if reports.is_empty() {
        println!("no Vulkan device found (run `make deps` for lavapipe)");
    }
    for r in &reports {
        print!("{r}");
    }
    if let Some(p) = &json {
        let mut o = Outputs::new();
        o.json(&reports, p)?;
        o.commit()?;
    }
    Ok(())
}
