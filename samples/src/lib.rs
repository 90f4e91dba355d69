//! Shared set-up of the command line and the samples: finding shipped scenes and the shading
//! options every command takes.
pub mod kmap;
pub mod labels;
pub mod measure;
pub mod methods;
pub mod profile;
pub mod viewer;

use std::path::{Path, PathBuf};

use anisophong::scene::input::InputLimits;
use anisophong::scene::MeshFiles;
use anisophong::{
    Bary, Edge, EngineError, Footprint, Mode, Normals, Pattern, Scene, ShadingOptions,
};
use clap::Args;

/// The folder of the shipped scenes in the source tree this binary was built from (it may be
/// gone: a copied or installed binary uses `ANISOPHONG_SCENES` or its embedded copies).
pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// The shipped scenes, embedded in the binary (name, TOML): a copied or installed binary renders
/// them from any folder.
pub const EMBEDDED_SCENES: &[(&str, &str)] = &[
    ("box-textured", include_str!("../scenes/box-textured.toml")),
    ("bunny", include_str!("../scenes/bunny.toml")),
    (
        "checker-plane-gltf",
        include_str!("../scenes/checker-plane-gltf.toml"),
    ),
    ("dense-grid", include_str!("../scenes/dense-grid.toml")),
    ("far-sphere", include_str!("../scenes/far-sphere.toml")),
    ("spot", include_str!("../scenes/spot.toml")),
    (
        "spot-16-lights",
        include_str!("../scenes/spot-16-lights.toml"),
    ),
    ("spot-lights", include_str!("../scenes/spot-lights.toml")),
    ("suzanne", include_str!("../scenes/suzanne.toml")),
    ("teapot", include_str!("../scenes/teapot.toml")),
    (
        "textured-plane",
        include_str!("../scenes/textured-plane.toml"),
    ),
    ("wavy-grazing", include_str!("../scenes/wavy-grazing.toml")),
];

/// The meshes the shipped scenes name (`../models/NAME.obj`), with their material files and
/// textures, embedded likewise.
pub const EMBEDDED_MODELS: &[(&str, &[u8])] = &[
    (
        "BoxTextured.gltf",
        include_bytes!("../models/BoxTextured.gltf"),
    ),
    (
        "checker-plane.gltf",
        include_bytes!("../models/checker-plane.gltf"),
    ),
    (
        "checker-plane.mtl",
        include_bytes!("../models/checker-plane.mtl"),
    ),
    (
        "checker-plane.obj",
        include_bytes!("../models/checker-plane.obj"),
    ),
    ("checker.png", include_bytes!("../models/checker.png")),
    ("spot.obj", include_bytes!("../models/spot.obj")),
    (
        "stanford-bunny.obj",
        include_bytes!("../models/stanford-bunny.obj"),
    ),
    ("suzanne.obj", include_bytes!("../models/suzanne.obj")),
    ("teapot.obj", include_bytes!("../models/teapot.obj")),
];

/// Where a scene comes from.
#[derive(Clone, Debug)]
pub enum SceneSource {
    /// A scene file (a path given, or a shipped scene found in a folder).
    File(PathBuf),
    /// A shipped scene embedded in the binary, by name.
    Embedded(&'static str),
}

impl SceneSource {
    /// Load it, its files within `limits`.
    pub fn load(&self, limits: &InputLimits) -> Result<Scene, EngineError> {
        match self {
            SceneSource::File(p) => Scene::load_with(p, limits),
            SceneSource::Embedded(name) => parse_embedded(name, &|text| text.to_string()),
        }
    }

    /// How messages and reports name it.
    pub fn display(&self) -> String {
        match self {
            SceneSource::File(p) => p.display().to_string(),
            SceneSource::Embedded(name) => format!("{name} (embedded)"),
        }
    }
}

/// SCENE is a path to a .toml file, or the name of a shipped scene, found in this order:
/// `$ANISOPHONG_SCENES/NAME.toml`, then `scenes/NAME.toml` beside the executable (an installed
/// copy's), then the copy embedded in the binary (`samples/scenes/NAME.toml` and its models as
/// they were when it was built: a copied binary renders them from any folder).
pub fn resolve_scene(scene: &str) -> Result<SceneSource, EngineError> {
    let p = PathBuf::from(scene);
    if p.exists() {
        return Ok(SceneSource::File(p));
    }
    let is_name = !scene.contains('/') && !scene.ends_with(".toml") && !scene.is_empty();
    if is_name {
        let mut dirs: Vec<PathBuf> = Vec::new();
        if let Some(d) = std::env::var_os("ANISOPHONG_SCENES").filter(|d| !d.is_empty()) {
            dirs.push(d.into());
        }
        if let Some(exe_dir) = std::env::current_exe()
            .ok()
            .and_then(|e| e.parent().map(PathBuf::from))
        {
            dirs.push(exe_dir.join("scenes"));
        }
        for d in dirs {
            let f = d.join(format!("{scene}.toml"));
            if f.is_file() {
                return Ok(SceneSource::File(f));
            }
        }
        if let Some((name, _)) = EMBEDDED_SCENES.iter().find(|(n, _)| *n == scene) {
            return Ok(SceneSource::Embedded(name));
        }
    }
    let names: Vec<&str> = EMBEDDED_SCENES.iter().map(|(n, _)| *n).collect();
    Err(EngineError::Scene(format!(
        "{scene}: no such scene file, nor a shipped scene (shipped: {})",
        names.join(", ")
    )))
}

/// A shipped scene (or a scene file) loaded with the default input limits.
pub fn load_scene(scene: &str) -> Result<Scene, EngineError> {
    resolve_scene(scene)?.load(&InputLimits::default())
}

/// [`load_scene`] with every object spinning `deg` degrees a frame about its y axis: the
/// scene's text with `spin_deg_per_frame = deg` given to each `[[objects]]` entry (the bench's
/// spinning motion sequences; a scene whose objects spin already is refused, its key twice).
pub fn load_scene_spinning(scene: &str, deg: f64) -> Result<Scene, EngineError> {
    let spin = |text: &str| {
        text.split_inclusive('\n')
            .map(|line| match line.trim() {
                "[[objects]]" => format!("{line}spin_deg_per_frame = {deg}\n"),
                _ => line.to_string(),
            })
            .collect::<String>()
    };
    match resolve_scene(scene)? {
        SceneSource::File(p) => {
            let text = std::fs::read_to_string(&p)
                .map_err(|e| EngineError::Scene(format!("{}: {e}", p.display())))?;
            Scene::parse(&spin(&text), &p, p.parent().unwrap_or(Path::new(".")))
        }
        SceneSource::Embedded(name) => parse_embedded(name, &spin),
    }
}

/// The shipped scene `name` embedded in the binary, its text through `edit`, parsed with the
/// embedded models.
fn parse_embedded(name: &str, edit: &dyn Fn(&str) -> String) -> Result<Scene, EngineError> {
    let (_, text) = EMBEDDED_SCENES
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| EngineError::Scene(format!("{name}: no embedded scene")))?;
    let path = PathBuf::from(format!("{name}.toml (embedded)"));
    let meshes = MeshFiles::Embedded(EMBEDDED_MODELS);
    Scene::parse_from(&edit(text), &path, Path::new("embedded/scenes"), &meshes)
}

/// A usage error: the command line itself is wrong (an unknown flag, a missing or malformed
/// value, a number out of its range, a flag that does not apply to the mode). `anisophong`
/// exits with status 2 for it, and 1 for every other error (a scene, a file, the device).
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// `e` (an option's refusal) as a usage error, in the command line's words.
pub fn usage(e: impl Into<anyhow::Error>) -> anyhow::Error {
    let e = e.into();
    anyhow::Error::new(Usage(cli_words(&e)))
}

/// A usage error of `message` (a flag's range check).
pub fn usage_error(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(Usage(message.into()))
}

/// The output transform's flags (`render`, `cpu`, `reference`, `view`): what a PNG (or the
/// window) shows. EXR and every comparison stay linear radiance.
#[derive(Args, Clone, Debug, Default)]
pub struct ToneArgs {
    /// Exposure compensation for the PNG, in stops (the radiance times 2^EV; default 0).
    #[arg(long, allow_negative_numbers = true)]
    pub exposure: Option<f64>,
    /// The PNG's tone curve: none (clamp to [0, 1], the default), aces (Hill's ACES fit), agx
    /// (Sobotka's AgX base) or pbr-neutral (Khronos PBR Neutral).
    #[arg(long)]
    pub tonemap: Option<String>,
}

impl ToneArgs {
    /// The output transform the flags ask for; `Err` is a usage error naming the flag.
    pub fn transform(&self) -> anyhow::Result<anisophong::tonemap::OutputTransform> {
        let tonemap = match &self.tonemap {
            Some(t) => t.parse::<anisophong::tonemap::Tonemap>().map_err(usage)?,
            None => anisophong::tonemap::Tonemap::None,
        };
        anisophong::tonemap::OutputTransform::new(self.exposure.unwrap_or(0.0), tonemap)
            .map_err(usage)
    }
}

/// The exit status of a usage error.
pub const USAGE_EXIT: u8 = 2;

/// Whether `e` is a usage error: a [`Usage`], or the engine's refusal of an option or an image
/// size (worded with the flags by [`cli_words`]).
pub fn is_usage_error(e: &anyhow::Error) -> bool {
    e.downcast_ref::<Usage>().is_some()
        || matches!(
            e.downcast_ref::<EngineError>(),
            Some(EngineError::Option(_))
        )
}

/// Every value-taking flag of `cmd` and its subcommands takes a negative number as its value
/// (`--orbit -30`, `--samples -1`: clap reads them as flags otherwise), which the flag's own
/// range check then accepts or refuses in a sentence.
fn negative_numbers(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|a| a.allow_negative_numbers(true))
        .mut_subcommands(negative_numbers)
}

/// Parse the process's arguments into `T`: `--help` and `--version` print and exit 0; any
/// other error of the command line prints one sentence (clap's first line, its tips, and where
/// to find the flags) and exits with [`USAGE_EXIT`].
pub fn parse_command_line<T: clap::Parser>() -> T {
    match parse_args(std::env::args_os()) {
        Ok(t) => t,
        Err(Parsed::Printed(code)) => std::process::exit(code),
        Err(Parsed::Usage(sentence)) => {
            eprintln!("error: {sentence}");
            std::process::exit(USAGE_EXIT.into())
        }
    }
}

/// What parsing a command line gave besides its values.
#[derive(Debug)]
pub enum Parsed {
    /// Help or the version was printed: exit with this status.
    Printed(i32),
    /// A usage error, as one sentence.
    Usage(String),
}

/// [`parse_command_line`] of `args` (the program's name first), without exiting.
pub fn parse_args<T: clap::Parser, I, A>(args: I) -> Result<T, Parsed>
where
    I: IntoIterator<Item = A>,
    A: Into<std::ffi::OsString> + Clone,
{
    let mut cmd = negative_numbers(T::command());
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    // The subcommand given (the first argument that names one), for the sentence's pointer
    // to its --help where clap's text has no usage line.
    let named = args
        .iter()
        .skip(1)
        .filter_map(|a| a.to_str())
        .find(|a| cmd.get_subcommands().any(|c| c.get_name() == *a))
        .map_or(cmd.get_name().to_string(), |sub| {
            format!("{} {sub}", cmd.get_name())
        });
    let matches = cmd.try_get_matches_from_mut(args);
    let e = match matches.and_then(|m| T::from_arg_matches(&m)) {
        Ok(t) => return Ok(t),
        Err(e) => e.format(&mut cmd),
    };
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            Err(Parsed::Printed(0))
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => Err(Parsed::Usage(format!(
            "a subcommand is missing (`{} --help` lists them)",
            cmd.get_name()
        ))),
        _ => Err(Parsed::Usage(usage_sentence(
            &e.render().to_string(),
            &named,
        ))),
    }
}

/// One sentence of clap's error text: its first line (a flag's refused value worded as the
/// project's range checks word it, `--width -5 is out of range; ...`), the arguments it lists,
/// its tips, and the command whose `--help` lists the flags (from its usage line).
fn usage_sentence(text: &str, named: &str) -> String {
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let first = lines
        .next()
        .unwrap_or("the command line is not valid")
        .trim_start_matches("error:")
        .trim()
        .to_string();
    let mut sentence = flag_value_sentence(&first).unwrap_or(first);
    sentence = sentence.trim_end_matches('.').to_string();
    let mut command = None;
    for l in lines {
        if let Some(tip) = l.strip_prefix("tip:") {
            sentence += &format!("; {}", tip.trim().trim_end_matches('.'));
        } else if let Some(u) = l.strip_prefix("Usage:") {
            let words: Vec<&str> = u
                .split_whitespace()
                .take_while(|w| !w.starts_with(['[', '<', '-']))
                .collect();
            command = Some(words.join(" "));
        } else if l.starts_with('<') || l.starts_with("--") {
            // A missing argument clap lists on a line of its own.
            sentence += &format!(" {l}");
        }
    }
    let command = command.unwrap_or_else(|| named.to_string());
    let sentence = anisophong::scene::input::clip(&sentence).into_owned();
    format!("{sentence} (`{command} --help` lists the flags)")
}

/// clap's "invalid value 'V' for '--flag <NAME>': V is out of range; ..." as "--flag V is out
/// of range; ...", where the reason begins with the value (the project's value parsers'
/// words, [`whole`]).
fn flag_value_sentence(first: &str) -> Option<String> {
    let rest = first.strip_prefix("invalid value '")?;
    let (value, rest) = rest.split_once("' for '")?;
    let (flag, reason) = rest.split_once("': ")?;
    let flag = flag.split_whitespace().next()?;
    reason
        .starts_with(value)
        .then(|| format!("{flag} {reason}"))
}

/// A whole-number flag's value parser: any integer the command line gives, negative ones too
/// (`--width -5`), refused in the project's words where it is outside `LO..=HI`.
pub fn whole<T: TryFrom<i64>, const LO: i64, const HI: i64>(s: &str) -> Result<T, String> {
    let v: i64 = match s.trim().parse() {
        Ok(v) => v,
        // Beyond i64 either way: out of range as well, if it is a number at all.
        Err(_)
            if s.trim()
                .trim_start_matches('-')
                .bytes()
                .all(|b| b.is_ascii_digit()) =>
        {
            return Err(format!("{s} is out of range; it must be from {LO} to {HI}"))
        }
        Err(_) => return Err(format!("{s} is not a whole number")),
    };
    if !(LO..=HI).contains(&v) {
        return Err(format!("{s} is out of range; it must be from {LO} to {HI}"));
    }
    T::try_from(v).map_err(|_| format!("{s} is out of range; it must be from {LO} to {HI}"))
}

/// An error in the command line's words: an option named by its flag (`--samples 100 is out
/// of range`), where the library names the field (`ShadingOptions::samples 100 ...`).
pub fn cli_words(e: &anyhow::Error) -> String {
    match e.downcast_ref::<EngineError>() {
        Some(EngineError::Option(o)) => o.with_flags(),
        _ => format!("{e:#}"),
    }
}

/// The pipeline cache file (vk/pipeline_cache.rs) of `--pipeline-cache`: the path given,
/// none for `none`, and by default `$XDG_CACHE_HOME/anisophong/pipelines.bin` (else
/// `$HOME/.cache/anisophong/pipelines.bin`; none where neither is set).
pub fn pipeline_cache_path(flag: Option<&str>) -> Option<PathBuf> {
    match flag {
        Some("none") => None,
        Some(path) => Some(PathBuf::from(path)),
        None => std::env::var_os("XDG_CACHE_HOME")
            .filter(|d| !d.is_empty())
            .map(PathBuf::from)
            .or_else(|| {
                std::env::var_os("HOME")
                    .filter(|d| !d.is_empty())
                    .map(|h| PathBuf::from(h).join(".cache"))
            })
            .map(|d| d.join("anisophong").join("pipelines.bin")),
    }
}

/// The arguments `SCENE WIDTH HEIGHT K` of the research examples (their `usage` line where
/// they are not four, a sentence naming the one that is not a whole number).
pub fn scene_size_k_args(usage: &str) -> anyhow::Result<(String, (u32, u32), u32)> {
    use anyhow::Context;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [name, w, h, k] = args.as_slice() else {
        anyhow::bail!("usage: {usage}");
    };
    let whole = |s: &String, what: &str| -> anyhow::Result<u32> {
        s.parse()
            .with_context(|| format!("{what} must be a whole number"))
    };
    Ok((
        name.clone(),
        (whole(w, "WIDTH")?, whole(h, "HEIGHT")?),
        whole(k, "K")?,
    ))
}

/// Load the pipeline cache file `path` into `gpu` (and the process's SPIR-V cache): a note
/// where it is not used (other sources, damaged); an error only where it cannot be read.
pub fn load_pipeline_cache(
    gpu: &anisophong::Gpu,
    path: Option<&Path>,
) -> Result<Vec<String>, EngineError> {
    use anisophong::render::{load_pipeline_cache, PipelineCacheLoad as Loaded};
    let Some(path) = path else {
        return Ok(Vec::new());
    };
    Ok(match load_pipeline_cache(gpu, path)? {
        Loaded::Unused(why) => vec![format!(
            "{}: the pipeline cache is not used ({why}); it is written anew",
            path.display()
        )],
        Loaded::Missing | Loaded::Used { .. } => Vec::new(),
    })
}

/// A pipeline cache file's contents taken from a live device ([`take_pipeline_cache`]), to be
/// written once the device is gone: a run drops its device, and so counts the validation
/// messages of its teardown, before it decides to write anything.
pub struct TakenPipelineCache {
    path: PathBuf,
    bytes: Result<Vec<u8>, EngineError>,
}

/// `gpu`'s pipeline cache (and the SPIR-V this process compiled), for the file `path` (None:
/// no file).
pub fn take_pipeline_cache(
    gpu: &anisophong::Gpu,
    path: Option<&Path>,
) -> Option<TakenPipelineCache> {
    Some(TakenPipelineCache {
        path: path?.to_path_buf(),
        bytes: anisophong::render::pipeline_cache_contents(gpu),
    })
}

impl TakenPipelineCache {
    /// Write the file atomically, its folder made where it is missing: a note where it
    /// cannot be written (a cache is not worth failing a run for).
    pub fn write(self) -> Option<String> {
        let path = &self.path;
        let write = || -> Result<(), EngineError> {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| EngineError::io(dir, e))?;
            }
            let bytes = self.bytes?;
            anisophong::output::write_atomic(path, |tmp| {
                std::fs::write(tmp, &bytes).map_err(|e| EngineError::io(tmp, e))
            })
        };
        write()
            .err()
            .map(|e| format!("the pipeline cache was not saved: {e}"))
    }
}

/// Write `gpu`'s pipeline cache to `path` now ([`TakenPipelineCache::write`]).
pub fn save_pipeline_cache(gpu: &anisophong::Gpu, path: Option<&Path>) -> Option<String> {
    take_pipeline_cache(gpu, path)?.write()
}

/// Fail where the validation layer said anything (a warning or an error): the bench's and
/// the viewer's end-of-run check.
pub fn fail_on_validation_messages(
    counts: &anisophong::vk::ValidationCounts,
) -> anyhow::Result<()> {
    match counts.summary() {
        Some(summary) => anyhow::bail!("{summary}"),
        None => Ok(()),
    }
}

/// Shading options shared by `render` and `reference`.
#[derive(Args, Clone, Debug)]
pub struct ShadingArgs {
    /// Shading method.
    #[arg(long, default_value = "phong")]
    pub mode: String,
    /// Normal field for per-pixel modes: linear or quadratic (formula 2). Default: quadratic
    /// for aniso, linear for phong.
    #[arg(long)]
    pub normals: Option<String>,
    /// aniso: footprint samples per pixel K, 1..=64 (default 16), or `auto` (each pixel takes
    /// the K its footprint needs, up to --max-samples); ssaa: the factor s per axis, 1..=8
    /// (default 4).
    #[arg(long)]
    pub samples: Option<String>,
    /// --samples auto: the most samples a pixel may take, 1..=64 (K is a power of two;
    /// default 64).
    #[arg(long, value_parser = crate::whole::<u32, 1, 64>)]
    pub max_samples: Option<u32>,
    /// --samples auto: the estimated error allowed per pixel, in radiance units (the
    /// shading's range over the footprint divided by K; default 0.04).
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// --samples auto: how K is chosen: estimate (from the centre's data, before any sample;
    /// the default) or two-stage (4 samples, then more where their spread exceeds the
    /// tolerance: 4 + K2 in all, K2 up to --max-samples).
    #[arg(long)]
    pub adaptive: Option<String>,
    /// Edge policy: clip, enlarged, hybrid (the default) or walk (a sample outside its
    /// triangle walks the mesh to the triangle its ray meets and is shaded there).
    #[arg(long)]
    pub edge: Option<String>,
    /// --edge walk: the most edge crossings of one sample, 1..=64 (default 16).
    #[arg(long, value_parser = crate::whole::<u32, 1, 64>)]
    pub max_walk: Option<u32>,
    /// --edge walk: where a walk ends early (a boundary, the cap, a silhouette no track
    /// passes): enlarged (the start triangle's enlarged field; the default), extrapolate (the
    /// last triangle's field beyond its edges) or drop (the sample is rejected).
    #[arg(long)]
    pub walk_fallback: Option<String>,
    /// --edge walk: where a sample's ray passes over a silhouette: crest (the default; the
    /// last triangle facing the eye, at its point nearest the sample: the ray grazes the
    /// surface there) or fallback (--walk-fallback).
    #[arg(long)]
    pub walk_silhouette: Option<String>,
    /// Coverage antialiasing: colour and depth kept at N samples (1, 2, 4 or 8, as the device
    /// supports), the fragment stage run once per pixel per covering triangle, the samples
    /// averaged (the EXR's alpha is the coverage). For gouraud, phong, aniso and specaa
    /// (default 1). With --pipeline deferred --edge walk: N visibility samples per pixel (a
    /// second, multisampled visibility pass), whose triangles join the pixel's candidates.
    #[arg(long, value_parser = crate::whole::<u32, 1, 8>)]
    pub msaa: Option<u32>,
    /// aniso with --msaa: limit the footprint's samples to the part of the pixel the fragment
    /// covers (the nearest rasterisation sample in gl_SampleMaskIn): true (default) or false
    /// (the whole footprint).
    #[arg(long, action = clap::ArgAction::Set)]
    pub footprint_coverage: Option<bool>,
    /// Footprint: jacobian (first-order ellipse; the default) or exact (per-sample
    /// back-projection).
    #[arg(long)]
    pub footprint: Option<String>,
    /// Sample pattern: spiral (the default), or rotated (the spiral rotated per pixel).
    #[arg(long)]
    pub pattern: Option<String>,
    /// A textured scene's texture filtering: auto (the default: anisotropic where a pixel
    /// fetches once, trilinear for each of a footprint's samples), anisotropic (the
    /// device's, up to 16x, trilinear where it has none) or trilinear, for every fetch.
    #[arg(long)]
    pub texture_filter: Option<String>,
    /// Footprint disk radius in pixels (default 1/sqrt(pi), the disk of the pixel's area).
    #[arg(long)]
    pub radius: Option<f64>,
    /// The footprint pipeline's stage: geometry (a geometry stage emits the enlarged triangle
    /// per vertex; the default where the device has geometry shaders) or storage (no geometry
    /// stage; the fragment stage reads the per-triangle record by the index its provoking
    /// vertex carries; the default where the device has none). Both give the same image.
    #[arg(long)]
    pub stage: Option<String>,
    /// Where the shading runs: forward (the draw's fragment stage; the default) or deferred
    /// (a visibility pass writing what each pixel centre sees, then a compute pass shading
    /// every pixel once; phong, specaa and aniso).
    #[arg(long)]
    pub pipeline: Option<String>,
    /// The deferred candidate walk's passes (--pipeline deferred --edge walk, K above 1):
    /// auto (the default: wavefront with --samples auto, fused with a fixed K, the faster of
    /// the two for each on llvmpipe), fused (one invocation per pixel over its samples and
    /// walks) or wavefront (a pass per pixel, per sample, per walking sample, then a resolve).
    /// The same image either way.
    #[arg(long)]
    pub deferred_passes: Option<String>,
    /// Barycentric form of the inside test: robust (signed; the default) or paper (side
    /// lengths).
    #[arg(long)]
    pub bary: Option<String>,
    /// Epsilon of the inside test.
    #[arg(long)]
    pub bary_eps: Option<f64>,
    /// The longest ratio of the footprint ellipse's axes (default 64); beyond it, at grazing
    /// views, the major axis is shortened. `inf` turns the clamp off. (Not the deferred
    /// walk's: its footprint is the disk on the screen, each sample a ray.)
    #[arg(long)]
    pub max_anisotropy: Option<f64>,
    /// Subdivision depth limit for the pre-pass of the footprint pipeline (0 turns it off;
    /// default 4).
    #[arg(long, value_parser = crate::whole::<u32, 0, 8>)]
    pub max_subdiv: Option<u32>,
    /// specaa parameters as a named preset: tk21 (default), filament or godot.
    #[arg(long)]
    pub specaa_preset: Option<String>,
    /// specaa variance scale sigma^2 (overrides the preset).
    #[arg(long)]
    pub specaa_sigma2: Option<f64>,
    /// specaa clamp kappa (overrides the preset).
    #[arg(long)]
    pub specaa_kappa: Option<f64>,
    /// Temporal antialiasing over the frames rendered (`--frames N`, `--orbit`): each frame's
    /// camera jittered by a sub-pixel Halton (2, 3) offset, blended into a history
    /// reprojected by depth and the camera's motion (and a moving object's pixels by the
    /// object's own), clamped to the neighbourhood's variance box in YCoCg. Any mode, forward
    /// and deferred.
    #[arg(long)]
    pub taa: bool,
    /// --taa: the current frame's weight in the blend, in (0, 1] (default 0.2).
    #[arg(long)]
    pub taa_alpha: Option<f64>,
    /// --taa: the variance box's half-width in standard deviations (default 1).
    #[arg(long)]
    pub taa_gamma: Option<f64>,
    /// --taa: clamp the history to the neighbourhood's variance box: true (default) or false.
    #[arg(long, action = clap::ArgAction::Set)]
    pub taa_clip: Option<bool>,
    /// --taa: jitter the camera: true (default) or false (the history without sub-pixel
    /// offsets).
    #[arg(long, action = clap::ArgAction::Set)]
    pub taa_jitter: Option<bool>,
}

impl ShadingArgs {
    /// The options these flags give: `ShadingOptions::new(mode)` (the one place of every
    /// default) with each given flag applied, validated, and refused in one sentence where a
    /// flag does not apply to the mode (or to the options it depends on).
    pub fn options(&self) -> Result<ShadingOptions, EngineError> {
        let mode: Mode = self.mode.parse()?;
        let mut o = ShadingOptions::new(mode);
        if let Some(n) = &self.normals {
            o.normals = n.parse::<Normals>()?;
        }
        self.apply_samples(&mut o)?;
        if let Some(m) = self.max_anisotropy {
            o.max_anisotropy = m;
        }
        if let Some(p) = &self.specaa_preset {
            (o.specaa_sigma2, o.specaa_kappa) = anisophong::options::specaa_preset(p)?;
        }
        if let Some(v) = self.specaa_sigma2 {
            o.specaa_sigma2 = v;
        }
        if let Some(v) = self.specaa_kappa {
            o.specaa_kappa = v;
        }
        if let Some(e) = &self.edge {
            o.edge = e.parse::<Edge>()?;
        }
        if let Some(n) = self.max_walk {
            o.max_walk = n;
        }
        if let Some(n) = self.msaa {
            o.msaa = n;
        }
        if let Some(c) = self.footprint_coverage {
            o.footprint_coverage = c;
        }
        if let Some(f) = &self.walk_fallback {
            o.walk_fallback = f.parse::<anisophong::WalkFallback>()?;
        }
        if let Some(w) = &self.walk_silhouette {
            o.walk_silhouette = w.parse::<anisophong::WalkSilhouette>()?;
        }
        if let Some(f) = &self.footprint {
            o.footprint = f.parse::<Footprint>()?;
        }
        if let Some(p) = &self.pattern {
            o.pattern = p.parse::<Pattern>()?;
        }
        if let Some(f) = &self.texture_filter {
            o.texture_filter = f.parse::<anisophong::TextureFilter>()?;
        }
        if let Some(b) = &self.bary {
            o.bary = b.parse::<Bary>()?;
        }
        if let Some(stage) = &self.stage {
            o.stage = stage.parse::<anisophong::Stage>()?;
        }
        if let Some(p) = &self.pipeline {
            o.pipeline = p.parse::<anisophong::RenderPath>()?;
        }
        if let Some(p) = &self.deferred_passes {
            o.deferred_passes = p.parse::<anisophong::DeferredPasses>()?;
        }
        if let Some(r) = self.radius {
            o.radius = r;
        }
        if let Some(e) = self.bary_eps {
            o.bary_eps = e;
        }
        if let Some(d) = self.max_subdiv {
            o.max_subdiv = d;
        }
        self.apply_taa(&mut o)?;
        // The flags first, each named as given; then the values.
        self.refuse_flags_that_do_not_apply(&o)?;
        o.validate()?;
        Ok(o)
    }

    /// `--samples` (a count or `auto`, with `--max-samples`), `--tolerance` and `--adaptive`.
    fn apply_samples(&self, o: &mut ShadingOptions) -> Result<(), EngineError> {
        match self.samples.as_deref() {
            Some("auto") => {
                o.adaptive = true;
                o.samples = self.max_samples.unwrap_or(anisophong::options::MAX_SAMPLES);
            }
            Some(k) => {
                o.samples = match k.parse::<i64>() {
                    Ok(n) => u32::try_from(n).map_err(|_| {
                        EngineError::options(format!(
                            "--samples {k} is out of range; it must be a count (K from 1 to {}, \
                             ssaa's s from 1 to {}) or 'auto'",
                            anisophong::options::MAX_SAMPLES,
                            anisophong::options::MAX_SSAA
                        ))
                    })?,
                    Err(_) => {
                        return Err(EngineError::options(format!(
                            "--samples '{}' is neither a count nor 'auto'",
                            anisophong::scene::input::clip(k)
                        )))
                    }
                };
            }
            None => {}
        }
        if let Some(t) = self.tolerance {
            o.tolerance = t;
        }
        if let Some(a) = &self.adaptive {
            if !o.adaptive {
                return Err(EngineError::options(format!(
                    "--adaptive {a} chooses how --samples auto picks K; give --samples auto"
                )));
            }
            o.adaptive_mode = a.parse::<anisophong::Adaptive>()?;
        }
        Ok(())
    }

    /// `--taa` and its knobs (each refused without it).
    fn apply_taa(&self, o: &mut ShadingOptions) -> Result<(), EngineError> {
        let taa_flags = [
            ("--taa-alpha", self.taa_alpha.is_some()),
            ("--taa-gamma", self.taa_gamma.is_some()),
            ("--taa-clip", self.taa_clip.is_some()),
            ("--taa-jitter", self.taa_jitter.is_some()),
        ];
        if self.taa {
            let d = anisophong::options::Taa::default();
            o.taa = Some(anisophong::options::Taa {
                alpha: self.taa_alpha.unwrap_or(d.alpha),
                gamma: self.taa_gamma.unwrap_or(d.gamma),
                clip: self.taa_clip.unwrap_or(d.clip),
                jitter: self.taa_jitter.unwrap_or(d.jitter),
            });
        } else if let Some((flag, _)) = taa_flags.iter().find(|(_, given)| *given) {
            return Err(EngineError::options(format!(
                "{flag} sets temporal antialiasing; give --taa"
            )));
        }
        Ok(())
    }

    /// A flag given for a mode it does not apply to is refused, naming both: the engine's rules
    /// (`ShadingOptions::applies`, which reads only the mode, pipeline, edge policy, `--samples
    /// auto` and `--msaa` of `o`), each flag mapped to the field it sets.
    fn refuse_flags_that_do_not_apply(&self, o: &ShadingOptions) -> Result<(), EngineError> {
        // Each flag is its field's name with dashes (`OptionError::with_flags`' default).
        let given: [(&str, bool); 20] = [
            ("samples", self.samples.is_some()),
            ("max_samples", self.max_samples.is_some()),
            ("tolerance", self.tolerance.is_some()),
            ("edge", self.edge.is_some()),
            ("footprint", self.footprint.is_some()),
            ("pattern", self.pattern.is_some()),
            ("radius", self.radius.is_some()),
            ("bary", self.bary.is_some()),
            ("bary_eps", self.bary_eps.is_some()),
            ("max_anisotropy", self.max_anisotropy.is_some()),
            ("max_subdiv", self.max_subdiv.is_some()),
            ("stage", self.stage.is_some()),
            ("max_walk", self.max_walk.is_some()),
            ("walk_fallback", self.walk_fallback.is_some()),
            ("walk_silhouette", self.walk_silhouette.is_some()),
            ("footprint_coverage", self.footprint_coverage.is_some()),
            ("deferred_passes", self.deferred_passes.is_some()),
            ("specaa_preset", self.specaa_preset.is_some()),
            ("specaa_sigma2", self.specaa_sigma2.is_some()),
            ("specaa_kappa", self.specaa_kappa.is_some()),
        ];
        for (field, given) in given {
            if given {
                o.applies(field).map_err(EngineError::Option)?;
            }
        }
        Ok(())
    }
}

/// Fit the footprint pipeline's stage to the device: without geometry shaders it runs on the
/// storage stage (the same image), unless `--stage geometry` was asked for (`given`), which is
/// refused in one sentence. Returns a note for the stats where the stage was changed.
pub fn fit_stage(
    o: &mut ShadingOptions,
    given: bool,
    gpu: &anisophong::Gpu,
) -> Result<Option<String>, EngineError> {
    if !o.uses_footprint_pipeline() || o.stage != anisophong::Stage::Geometry {
        return Ok(None);
    }
    if gpu.features.geometry_shader {
        return Ok(None);
    }
    if given {
        return Err(EngineError::options(format!(
            "--stage geometry needs geometry shaders, which '{}' lacks; use --stage storage \
             (the same image without a geometry stage)",
            gpu.name
        )));
    }
    o.stage = anisophong::Stage::Storage;
    Ok(Some(format!(
        "'{}' has no geometry shaders: the footprint pipeline runs on the storage stage",
        gpu.name
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_scene_and_model_is_embedded_and_loads_from_memory() {
        let mut on_disk: Vec<String> = std::fs::read_dir(scenes_dir())
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        on_disk.sort();
        let embedded: Vec<&str> = EMBEDDED_SCENES.iter().map(|(n, _)| *n).collect();
        assert_eq!(on_disk, embedded);
        for (name, _) in EMBEDDED_SCENES {
            let s = SceneSource::Embedded(name)
                .load(&InputLimits::default())
                .unwrap_or_else(|e| panic!("{e}"));
            let from_disk = Scene::load(&scenes_dir().join(format!("{name}.toml"))).unwrap();
            assert_eq!(s.triangle_count(), from_disk.triangle_count(), "{name}");
        }
    }
}
