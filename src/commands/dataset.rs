//! `irmodel dataset`: generates and saves the training set, in one arena
//! (the paper's L by default), several (`--arena A --arena B …`) or a
//! built-in recipe (`--recipe training-mix`), with one robot or a fresh
//! robot for every pose (`--randomize`);
//! `irmodel dataset import`: builds one from readings a real robot recorded.

use crate::data::dataset::Dataset;
use crate::data::generate::DatasetConfig;
use crate::robot::khepera::ir::IrSensors;
use crate::robot::khepera::profile::{IrProfile, DEFAULT_NAME};
use crate::robot::khepera::variation::Randomization;
use crate::support::error::{Error, Result};
use crate::support::paths::{self, name_or_path, named, Named};
use crate::support::staged::StagedDir;
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct DatasetArgs {
    #[command(subcommand)]
    pub command: Option<DatasetCommand>,
    #[command(flatten)]
    pub generate: GenerateArgs,
}

#[derive(Subcommand)]
pub enum DatasetCommand {
    /// Build a dataset from readings a real robot recorded at measured poses in a known arena.
    Import(ImportArgs),
}

#[derive(Args)]
pub struct ImportArgs {
    /// Recorded readings (CSV: x,y,theta_deg,ir0..ir7, optionally point,rotation).
    #[arg(long, value_name = "FILE.csv")]
    pub readings: PathBuf,
    /// The arena the robot was in (built-in name or file).
    #[arg(long)]
    pub arena: String,
    /// Output folder (receives poses.csv and manifest.json).
    #[arg(long)]
    pub out: PathBuf,
    /// The robot's calibrated IR profile, recorded in the manifest (readings are used as they are).
    #[arg(long, value_name = "PROFILE.toml")]
    pub ir_profile: Option<String>,
}

/// The flags of `irmodel dataset` (generation).
#[derive(Args)]
pub struct GenerateArgs {
    /// Arena (built-in name or file); repeat it for one set over several
    /// arenas, the points × rotations design in each [default: l-obstacle].
    #[arg(long = "arena", value_name = "ARENA")]
    pub arenas: Vec<String>,
    /// A built-in recipe of arenas instead: training-mix (the L, straight
    /// walls, concave and convex corners, thin walls, small cylinders).
    #[arg(long, conflicts_with = "arenas")]
    pub recipe: Option<String>,
    /// Number of training points.
    #[arg(long, default_value_t = DatasetConfig::default().points)]
    pub points: usize,
    /// Headings per point (72 = 5° steps).
    #[arg(long, default_value_t = DatasetConfig::default().rotations)]
    pub rotations: usize,
    /// Seed of the point choice and the sensor noise.
    #[arg(long, default_value_t = DatasetConfig::default().seed)]
    pub seed: u64,
    /// Output folder (receives poses.csv and manifest.json).
    #[arg(long, default_value = super::DEFAULT_DATASET_DIR)]
    pub out: PathBuf,
    /// Record the noise-free mean response instead of noisy readings.
    #[arg(long)]
    pub no_noise: bool,
    /// IR profile the simulated robot senses with: `default` or a profile file (`irmodel calibrate` writes one).
    #[arg(long, value_name = "PROFILE.toml", default_value = crate::robot::khepera::profile::DEFAULT_NAME)]
    pub ir_profile: String,
    /// Domain randomization: a fresh robot for every pose (IR parameters,
    /// background, noise, sensor mounts) and drawn surface reflectances for
    /// every point. SPEC: `default` (the Khepera I population spread around
    /// --ir-profile), a spread file (TOML), or `around:PROFILE` (a calibrated
    /// profile ± its standard errors).
    #[arg(long, value_name = "SPEC", num_args = 0..=1, default_missing_value = "default")]
    pub randomize: Option<String>,
}

pub fn run(a: &DatasetArgs) -> Result<()> {
    match &a.command {
        Some(DatasetCommand::Import(i)) => import(i),
        None => generate_command(&a.generate),
    }
}

fn import(a: &ImportArgs) -> Result<()> {
    let mut inputs = vec![named("--readings", &a.readings)];
    inputs.extend(name_or_path("--arena", &a.arena));
    inputs.extend(
        a.ir_profile
            .as_deref()
            .and_then(|p| name_or_path("--ir-profile", p)),
    );
    paths::check(&inputs, &[named("--out", &a.out)])?;
    let profile = a.ir_profile.as_deref().map(IrProfile::load).transpose()?;
    let d = crate::data::import::import(&a.readings, &a.arena, profile.as_ref())?;
    let staged = StagedDir::new(&a.out)?;
    d.save(staged.path())?;
    staged.commit()?;
    eprintln!(
        "imported {} readings at {} points from {} into {}",
        d.samples.len(),
        d.manifest.points,
        a.readings.display(),
        a.out.display()
    );
    Ok(())
}

fn generate_command(a: &GenerateArgs) -> Result<()> {
    let mut inputs: Vec<Named> = a
        .arenas
        .iter()
        .filter_map(|s| name_or_path("--arena", s))
        .collect();
    inputs.extend(name_or_path("--ir-profile", &a.ir_profile));
    let spec_file = a.randomize.as_deref().and_then(Randomization::spec_file);
    inputs.extend(spec_file.and_then(|f| name_or_path("--randomize", f)));
    paths::check(&inputs, &[named("--out", &a.out)])?;
    let centre = IrProfile::load(&a.ir_profile)?;
    let (centre, randomize) = match a.randomize.as_deref() {
        Some(spec) if spec.starts_with("around:") && a.ir_profile != DEFAULT_NAME => {
            return Err(Error::invalid(format!(
                "--randomize {spec} draws around that profile; leave out --ir-profile"
            )))
        }
        Some(spec) => {
            let (c, r) = Randomization::resolve(spec, &centre)
                .map_err(|e| e.for_flags(&[("randomize", "--randomize")]))?;
            (c, Some(r))
        }
        None => (centre, None),
    };
    let sensors = IrSensors::new(centre);
    let base = match &a.recipe {
        Some(r) => DatasetConfig::recipe(r).map_err(|e| e.for_flags(&[("recipe", "--recipe")]))?,
        None if a.arenas.is_empty() => DatasetConfig::default(),
        None => DatasetConfig {
            arenas: a.arenas.clone(),
            ..DatasetConfig::default()
        },
    };
    let config = DatasetConfig {
        points: a.points,
        rotations: a.rotations,
        seed: a.seed,
        noise: !a.no_noise,
        randomize,
        ..base
    };
    generate_with(&config, &sensors, &a.out)
        .map(|_| ())
        .map_err(|e| e.for_flags(&[("points", "--points"), ("rotations", "--rotations")]))
}

/// Generates the set of `config` (default IR profile), saves it to `out`
/// (staged: swapped in whole, see [`StagedDir`]) and says so.
pub fn generate(config: &DatasetConfig, out: &Path) -> Result<Dataset> {
    generate_with(config, &IrSensors::default(), out)
}

/// [`generate`] with the given sensors.
fn generate_with(config: &DatasetConfig, sensors: &IrSensors, out: &Path) -> Result<Dataset> {
    let staged = StagedDir::new(out)?;
    let d = Dataset::generate(config, sensors)?;
    d.save(staged.path())?;
    staged.commit()?;
    eprintln!(
        "wrote {} poses ({} points × {} rotations in {}{}{}) to {}",
        d.samples.len(),
        config.points,
        config.rotations,
        if config.arenas.len() > 1 {
            format!("each of {} arenas: ", config.arenas.len())
        } else {
            String::new()
        },
        config.arenas.join(", "),
        match &config.randomize {
            Some(r) => format!("; randomized: {}, {}", r.spec, r.draws),
            None => String::new(),
        },
        out.display()
    );
    Ok(d)
}
