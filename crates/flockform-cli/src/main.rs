//! The `flockform` command-line tool: parses arguments, does file I/O and
//! sets exit codes (0 success, 1 internal failure, 2 bad input); everything
//! else lives in the `flockform` library.

/// `println!` that returns the write error instead of panicking, so a closed
/// pipe (`flockform scenarios | head`) ends the program quietly.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($t)*)?
    }};
}

/// `print!` counterpart of [`say!`].
macro_rules! say_raw {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout(), $($t)*)?
    }};
}

mod bench;
mod compare;
mod map;
mod output;
mod sweep;

use anyhow::Context;
use clap::{Parser, Subcommand};
use flockform::guidance::GuidanceMode;
use flockform::robot::RobotPreset;
use flockform::run::RunOptions;
use flockform::scenario::{self, Overrides, ScenarioError, Source};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `compare`'s default methods: every method of this build, comma-separated
/// in registry order (`flockform::methods::METHODS`).
static DEFAULT_METHODS: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| flockform::methods::method_names().join(","));

#[derive(Parser)]
#[command(
    name = "flockform",
    version,
    about = "Plan and simulate MDRRF formation flocking of small wheeled robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum SweepAction {
    /// Merge the folders of a sweep's shards into the files an unsharded
    /// sweep writes (runs sorted by run id), naming missing or duplicated runs.
    Merge {
        /// The shard folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged folder.
        #[arg(long)]
        out: PathBuf,
        /// Merge even when runs are missing (listed in meta.json).
        #[arg(long)]
        partial: bool,
    },
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario; write trajectory, summary, metrics, events and recording,
    /// then draw the sheet, snapshot, plots, GIF and replay page (see README;
    /// `--outputs` chooses).
    Run {
        /// A scenario file, or the name of a built-in scenario (default: tunnel).
        scenario: Option<String>,
        /// Run on a ROS occupancy-grid map (a map_server YAML file naming a
        /// PGM or PNG image) instead of a scenario; needs --start and --goal,
        /// everything else defaulted (15 agents, mdrrf-ls, route guidance).
        #[arg(long, value_name = "MAP.yaml", conflicts_with_all = ["scenario", "params", "perturb"])]
        map: Option<String>,
        /// The formation's start X,Y[,HEADING_DEG] (m, degrees; heading
        /// default: towards the goal); overrides the scenario's.
        #[arg(long, value_name = "X,Y[,HEADING_DEG]", value_parser = parse_pose, allow_hyphen_values = true)]
        start: Option<([f64; 2], Option<f64>)>,
        /// The formation's goal X,Y[,HEADING_DEG] (m, degrees; heading
        /// default: the bearing from the start); overrides the scenario's.
        #[arg(long, value_name = "X,Y[,HEADING_DEG]", value_parser = parse_pose, allow_hyphen_values = true)]
        goal: Option<([f64; 2], Option<f64>)>,
        /// Set a generator parameter, NAME=VALUE (repeatable; `flockform scenarios` lists them).
        #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
        params: Vec<(String, String)>,
        /// Group method (overrides the scenario's `method.name`).
        #[arg(long)]
        method: Option<String>,
        /// Seed (overrides the scenario's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Number of agents (overrides the scenario's `agents`).
        #[arg(long)]
        agents: Option<usize>,
        /// Route guidance: `route` (default) or `none` (the paper's reactive
        /// mode, heading for the goal's bearing); overrides `[guidance] mode`.
        #[arg(long, value_name = "MODE", value_parser = parse_guidance)]
        guidance: Option<GuidanceMode>,
        /// Robot acceleration limits and noise for every group: `ideal` (the
        /// paper's robot: none), `wheeled` (a_max 0.5 m/s², α_max 20 rad/s²)
        /// or `noisy` (wheeled, plus range σ 5 mm, 5 % dropout, σ_v 5 % of v,
        /// σ_ω 0.1 rad/s); overrides the scenario's `[robot]` fields.
        #[arg(long, value_name = "PRESET", value_parser = parse_robot)]
        robot: Option<RobotPreset>,
        /// Perturb the scene: move every obstacle vertex by up to S m (and a
        /// generator's widths by up to ±S m), drawn from the seed; S in [0, 0.5].
        /// A perturbed scene that is not valid is bad input (exit 2).
        #[arg(long, value_name = "S")]
        perturb: Option<f64>,
        /// Output folder (default: out/<scenario>-<method>-seed<seed>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads for the parallel step (default: all cores; results are identical).
        #[arg(long)]
        threads: Option<usize>,
        /// Record a frame (recording.jsonl, and what the pictures are drawn from)
        /// every N steps (default: every 1 s of simulated time; trajectory.csv
        /// always has every step).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        record_every: Option<u64>,
        /// What to write, comma-separated: trajectory, timeseries, events,
        /// recording, sheet, snapshot, plots, gif, replay, mcap (run.mcap for
        /// Foxglove), summary, or all (the default: every one but mcap, which
        /// is written only when named, e.g. `all,mcap`). summary.json and
        /// scenario.toml are always written.
        #[arg(
            long,
            value_name = "LIST",
            value_delimiter = ',',
            default_value = "all"
        )]
        outputs: Vec<String>,
        /// Draw pictures, the GIF and the replay page after the run (the default).
        #[arg(long, overrides_with = "no_render")]
        render: bool,
        /// Skip drawing: write only the data files (the last of --render and --no-render wins).
        #[arg(long, overrides_with = "render")]
        no_render: bool,
        #[command(flatten)]
        draw: output::DrawArgs,
    },
    /// Draw the pictures, GIF, plots and replay page of a finished run.
    Render {
        /// A folder written by `flockform run` (holds scenario.toml and
        /// recording.jsonl, or an older recording.json).
        run_dir: PathBuf,
        /// Pictures to draw, comma-separated: sheet, snapshot, plots, gif,
        /// replay, or all (the default).
        #[arg(
            long,
            value_name = "LIST",
            value_delimiter = ',',
            default_value = "all"
        )]
        outputs: Vec<String>,
        #[command(flatten)]
        draw: output::DrawArgs,
    },
    /// Run several methods on the same scenario and seeds, in parallel, and
    /// tabulate every metric as its mean, the 95 % bootstrap confidence
    /// interval of the mean over seeds and the number of runs that define it
    /// (summary.csv/json add the standard deviation), with paired tests
    /// against the first method.
    Compare {
        /// A scenario file or built-in name (or --map with --pairs).
        #[arg(required_unless_present = "map")]
        scenario: Option<String>,
        /// Benchmark on a ROS map (map_server YAML): with --pairs N, N
        /// start/goal pairs drawn from the seeds in the map's largest free
        /// region (room for the formation at both ends, a route between),
        /// every method run on each.
        #[arg(long, value_name = "MAP.yaml", conflicts_with_all = ["scenario", "params", "randomize", "perturb", "seeds"], requires = "pairs")]
        map: Option<String>,
        /// With --map: how many pairs (seeds first-seed, first-seed+1, …, one pair each).
        #[arg(long, value_name = "N", requires = "map")]
        pairs: Option<u64>,
        /// With --map: least straight distance between a start and its goal, m.
        #[arg(long, value_name = "M", default_value_t = flockform::experiment::pairs::DEFAULT_PAIR_DISTANCE, requires = "map")]
        pair_distance: f64,
        /// Agents per formation (overrides the scenario's).
        #[arg(long)]
        agents: Option<usize>,
        /// Methods, comma-separated (default: every method of this build,
        /// in registry order; paired tests are against the first).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = DEFAULT_METHODS.as_str()
        )]
        methods: Vec<String>,
        /// Number of seeds (seeds first-seed, first-seed+1, …).
        #[arg(long, default_value_t = 4)]
        seeds: u64,
        /// First seed.
        #[arg(long, default_value_t = 1)]
        first_seed: u64,
        /// Generator parameter NAME=VALUE (repeatable; see `flockform scenarios`);
        /// with --randomize, the parameters given are fixed and the rest drawn.
        #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
        params: Vec<(String, String)>,
        /// Route guidance for every run: `route` or `none` (default: the scenario's).
        #[arg(long, value_name = "MODE", value_parser = parse_guidance)]
        guidance: Option<GuidanceMode>,
        /// Robot acceleration limits and noise for every group: `ideal` (the
        /// paper's robot: none), `wheeled` (a_max 0.5 m/s², α_max 20 rad/s²)
        /// or `noisy` (wheeled, plus range σ 5 mm, 5 % dropout, σ_v 5 % of v,
        /// σ_ω 0.1 rad/s); overrides the scenario's `[robot]` fields.
        #[arg(long, value_name = "PRESET", value_parser = parse_robot)]
        robot: Option<RobotPreset>,
        /// Draw every generator parameter uniformly within its documented range
        /// from each seed (a generator only). Draws the generator refuses are
        /// recorded as refused in runs.csv/json and counted in table.md.
        #[arg(long)]
        randomize: bool,
        /// Perturb each seed's scene: obstacle vertices by up to S m, a
        /// generator's widths by up to ±S m; S in [0, 0.5]. Perturbed scenes
        /// that are not valid are recorded as refused.
        #[arg(long, value_name = "S")]
        perturb: Option<f64>,
        /// Speeds: `method` (each method's own: MDRRF-LS 0.11/0.117 m/s, the
        /// others 0.07/0.075 m/s, unless the scenario sets them), `matched`
        /// (every method at the first method's pair) or VF,VA in m/s.
        #[arg(long, value_name = "SPEEDS", default_value = "method", value_parser = compare::parse_speeds)]
        speeds: compare::Speeds,
        /// Output folder (default: out/compare-<scenario> followed by what
        /// differs from the defaults: methods, seeds, parameters, options).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores; results are identical).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Run a parameter sweep from a plan file (TOML: a base scene, methods,
    /// seeds, and axes over generator parameters, run options and any
    /// scenario field; see docs/SWEEPS.md): one row per run in runs.csv and
    /// runs.jsonl as runs finish (resumable), then summary.csv, table.md and
    /// a plot per metric and axis. `sweep merge` joins shard folders.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepAction>,
        /// The plan file.
        #[arg(required = true)]
        plan: Option<PathBuf>,
        /// Output folder (default: out/sweep-<plan>, with -shard-K-of-N for a shard).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only shard K of N (0 ≤ K < N: the runs whose index in plan
        /// order is K modulo N), or `slurm`: K and N from the job array's
        /// SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT (--array=0-(N-1)).
        #[arg(long, value_name = "K/N|slurm", value_parser = sweep::parse_shard)]
        shard: Option<flockform::experiment::sweep::Shard>,
        /// Run only the plan's first N seeds (a smoke test).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        seeds: Option<u64>,
        /// `failed`: draw the sheet of each failed run (not every agent home,
        /// a collision, or refused) into <out>/runs/<run_id>/; `none`.
        #[arg(long, value_name = "WHICH", default_value = "none", value_parser = sweep::parse_pictures)]
        pictures: flockform::experiment::sweep::Pictures,
        /// Worker threads (default: all cores; results are identical).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Time the step loop. Without a scenario: the fixed workloads (tunnel,
    /// swarm at 1k, 10k and 100k agents), each configuration in its own
    /// process; with one: that scenario, as before. Prints agents, steps,
    /// agent-steps/s, ns per agent-step, real-time factor and peak memory
    /// per workload and thread count, and checks every thread count gives
    /// the same poses bit for bit.
    Bench {
        /// A scenario file or built-in name (default: the fixed workloads).
        scenario: Option<String>,
        /// Set a generator parameter of the scenario, NAME=VALUE (repeatable).
        #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
        params: Vec<(String, String)>,
        /// Number of agents (overrides the scenario's).
        #[arg(long)]
        agents: Option<usize>,
        /// Group method (overrides the scenario's).
        #[arg(long)]
        method: Option<String>,
        /// Steps to time per configuration (default: each workload's own; 400 for a scenario).
        #[arg(long)]
        steps: Option<u64>,
        /// Thread counts to compare, comma-separated (default: 1 and all cores).
        #[arg(long, value_delimiter = ',')]
        threads: Option<Vec<usize>>,
        /// Fixed workloads to run, comma-separated (default: all).
        #[arg(long, value_delimiter = ',', conflicts_with = "scenario")]
        workload: Option<Vec<String>>,
        /// Print the measurements as JSON.
        #[arg(long)]
        json: bool,
        /// Internal: run one workload at one thread count, print one JSON row.
        #[arg(long, hide = true)]
        child: bool,
    },
    /// Check a scenario file without running it (a ROS map's YAML file:
    /// read and described, as `map` does, without the picture).
    Validate {
        /// The scenario file (or a built-in name, or a map's .yaml file).
        file: String,
    },
    /// Describe a ROS occupancy-grid map (extent, resolution, free,
    /// occupied and unknown shares, the largest free region, two far-apart
    /// points a formation fits at, with its route between them) and draw
    /// it with a metre grid, to choose a start and a goal.
    Map {
        /// The map_server YAML file.
        map: String,
        /// Unknown cells: `occupied` (the default, as a run reads them) or `free`.
        #[arg(long, value_name = "HOW", default_value = "occupied", value_parser = map::parse_unknown)]
        unknown: flockform::world::map::UnknownCells,
        /// Formation size whose clearance the suggested points keep.
        #[arg(long, default_value_t = 15)]
        agents: usize,
        /// The picture (PNG; an SVG is written beside it; default out/map-<stem>.png).
        #[arg(long, value_name = "FILE.png")]
        out: Option<PathBuf>,
    },
    /// Print the JSON Schema of scenario files (for editors: completion and
    /// checking as you type; the same text as docs/scenario.schema.json).
    Schema,
    /// Print every scenario parameter with its unit, default, valid range
    /// and meaning (from the same declarations as the checks;
    /// `--markdown`: the text of docs/PARAMETERS.md).
    Params {
        /// Print Markdown (docs/PARAMETERS.md) instead of plain text.
        #[arg(long)]
        markdown: bool,
    },
    /// List the built-in scenarios, or print one as TOML.
    Scenarios {
        #[command(subcommand)]
        action: Option<ScenariosAction>,
    },
}

#[derive(Subcommand)]
enum ScenariosAction {
    /// Print a built-in scenario as TOML, ready to copy and edit.
    Show {
        /// Built-in scenario name.
        name: String,
        /// Set a generator parameter, NAME=VALUE (repeatable).
        #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
        params: Vec<(String, String)>,
        /// Seed of the random scenario content (and the start jitter).
        #[arg(long)]
        seed: Option<u64>,
    },
}

/// An error that is its message; `main` maps each type to an exit code.
macro_rules! message_error {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug)]
        pub(crate) struct $name(pub(crate) String);

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(&self.0)
            }
        }
        impl std::error::Error for $name {}
    };
}

message_error!(
    /// A failure caused by the user's input (exit code 2).
    BadInput
);
message_error!(
    /// A command stopped by Ctrl-C, with what it kept (exit code 130).
    Interrupted
);

/// Set by the first Ctrl-C (SIGINT): multi-run commands start no
/// new run and keep what finished. A second Ctrl-C ends the process at once
/// (what finished is already on disk).
pub(crate) fn interrupt_flag() -> &'static std::sync::atomic::AtomicBool {
    use std::sync::atomic::{AtomicBool, Ordering};
    static FLAG: AtomicBool = AtomicBool::new(false);
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            if FLAG.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!(
                "stopping: no new runs; the runs under way finish (Ctrl-C again to quit now)"
            );
        });
    });
    &FLAG
}

/// Blocks SIGXFSZ in this thread and every thread started after it, so a
/// write past a file-size limit (`ulimit -f`) fails with EFBIG, reported
/// as a write error with exit 2, instead of killing the process.
fn survive_file_size_limits() {
    #[cfg(unix)]
    {
        use nix::sys::signal::{SigSet, Signal};
        let mut set = SigSet::empty();
        set.add(Signal::SIGXFSZ);
        let _ = set.thread_block();
    }
}

fn main() -> ExitCode {
    survive_file_size_limits();
    if let Some(message) = non_utf8_argument(std::env::args_os().skip(1)) {
        eprintln!("error: {message}");
        return ExitCode::from(2);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let rendering = matches!(cli.command, Command::Render { .. });
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(b) = e.downcast_ref::<BadInput>() {
                eprintln!("error: {b}");
                ExitCode::from(2)
            } else if let Some(i) = e.downcast_ref::<Interrupted>() {
                eprintln!("{i}");
                ExitCode::from(130)
            } else if let Some(hint) = fixable_io(&e, rendering) {
                eprintln!("error: {e:#}\n  hint: {hint}");
                ExitCode::from(2)
            } else if e
                .downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            {
                ExitCode::SUCCESS
            } else {
                eprintln!("error: {e:#}");
                ExitCode::from(1)
            }
        }
    }
}

/// The first command-line argument that is not UTF-8, named (its flag, or
/// its position) with the fix: the argument parser's own message names
/// neither. Every path and name flockform takes is UTF-8 text.
fn non_utf8_argument(args: impl Iterator<Item = std::ffi::OsString>) -> Option<String> {
    let mut previous: Option<String> = None;
    for (i, a) in args.enumerate() {
        let Some(text) = a.to_str() else {
            let shown = a.to_string_lossy();
            let flag = shown
                .strip_prefix("--")
                .and_then(|f| f.split_once('='))
                .map(|(f, _)| format!("--{f}"))
                .or_else(|| previous.clone().filter(|p| p.starts_with('-')));
            let what = match flag {
                Some(f) => format!("the value of {f}"),
                None => format!("argument {} after `flockform`", i + 1),
            };
            return Some(format!(
                "{what}, `{shown}`, is not valid UTF-8 (shown with � for the bytes that are not)\n  hint: paths and names must be UTF-8: rename the file or folder, or link to it from a UTF-8 name (ln -s)"
            ));
        };
        previous = Some(text.to_string());
    }
    None
}

/// The fix for an I/O failure the user can fix (a full disk, a folder they
/// cannot write, a path through a file): those are exit 2, like bad input.
/// `rendering`: the command is `render`, which writes into the run folder
/// it is given (it has no `--out`).
fn fixable_io(e: &anyhow::Error, rendering: bool) -> Option<String> {
    let io = e.chain().find_map(|c| c.downcast_ref::<std::io::Error>())?;
    let hint = fixable_hint(io.kind())?;
    Some(match rendering {
        true => hint
            .replace("give --out a folder", "render a run folder")
            .replace("give --out another path", "give render another run folder"),
        false => hint.to_string(),
    })
}

fn fixable_hint(kind: std::io::ErrorKind) -> Option<&'static str> {
    use std::io::ErrorKind as K;
    Some(match kind {
        K::StorageFull => {
            "the disk is full: free some space, or give --out a folder on another disk"
        }
        K::PermissionDenied | K::ReadOnlyFilesystem => {
            "give --out a folder you can write (or fix the folder's permissions)"
        }
        K::NotADirectory => "a part of the path is a file, not a folder: give --out another path",
        K::FileTooLarge => {
            "the file system refuses a file this large: write fewer outputs (--outputs) or use another disk"
        }
        _ => return None,
    })
}

/// Sizes the global worker pool (`None`: every core).
/// Most steps `bench --steps` may time (a few minutes at 15 agents).
const MAX_BENCH_STEPS: u64 = 1_000_000;

/// Most worker threads `--threads` may ask for.
const MAX_THREADS: usize = 1024;

fn set_threads(threads: Option<usize>) -> anyhow::Result<()> {
    if let Some(t) = threads {
        if t == 0 || t > MAX_THREADS {
            return Err(BadInput(format!(
                "--threads {t} is out of range\n  hint: give 1–{MAX_THREADS}, or omit it to use every core"
            ))
            .into());
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .context("setting up worker threads")?;
    }
    Ok(())
}

/// Refuses `--outputs` naming what `--no-gif` or `--no-render` drops
/// (`--outputs gif --no-gif` would draw nothing and say nothing).
fn refuse_contradictions(outputs: &[String], no_gif: bool, no_render: bool) -> anyhow::Result<()> {
    let pictures = flockform::run::outputs::picture_names();
    let named = |n: &str| outputs.iter().any(|o| o.trim() == n);
    if no_gif && named("gif") {
        return Err(BadInput(
            "--outputs names gif and --no-gif drops it
  hint: give one of the two"
                .into(),
        )
        .into());
    }
    if no_render && let Some(p) = pictures.iter().find(|p| named(p)) {
        return Err(BadInput(format!(
            "--outputs names the picture {p} and --no-render drops every picture
  hint: give one of the two"
        ))
        .into());
    }
    Ok(())
}

/// Parses `NAME=VALUE`.
fn parse_robot(s: &str) -> Result<RobotPreset, String> {
    RobotPreset::named(s)
        .ok_or_else(|| format!("`{s}` is not a robot preset: use `ideal`, `wheeled` or `noisy`"))
}

fn parse_guidance(s: &str) -> Result<GuidanceMode, String> {
    match s {
        "route" => Ok(GuidanceMode::Route),
        "none" => Ok(GuidanceMode::None),
        _ => Err(format!(
            "`{s}` is not a guidance mode: use `route` or `none`"
        )),
    }
}

/// Parses `X,Y` or `X,Y,HEADING_DEG` (finite numbers).
fn parse_pose(s: &str) -> Result<([f64; 2], Option<f64>), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let nums: Option<Vec<f64>> = parts
        .iter()
        .map(|p| p.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect();
    match nums.as_deref() {
        Some([x, y]) => Ok(([*x, *y], None)),
        Some([x, y, h]) => Ok(([*x, *y], Some(*h))),
        _ => Err(format!(
            "`{s}` is not X,Y or X,Y,HEADING_DEG with finite numbers (e.g. --start 1.5,2.0 or --start 1.5,2.0,90)"
        )),
    }
}

fn parse_param(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(format!(
            "`{s}` is not NAME=VALUE (e.g. --param narrow_width=1.2)"
        )),
    }
}

/// Prepares a scene (`Scenario::prepare`: load, overrides, perturbation,
/// check, plan) and prints its warnings: every problem is bad input.
fn prepared(source: &Source, o: &Overrides) -> anyhow::Result<scenario::Prepared> {
    let p = prepare_shown(source, o, Some(scenario::OVERRIDES_CONTEXT)).map_err(bad)?;
    warn(&p.warnings);
    Ok(p)
}

/// `Scenario::prepare_as` with the route planning's progress on stderr
/// when it lasts (thousands of groups: [`output::RoutesProgress`]).
pub(crate) fn prepare_shown(
    source: &Source,
    o: &Overrides,
    context: Option<&str>,
) -> Result<scenario::Prepared, ScenarioError> {
    let routes = output::RoutesProgress::default();
    scenario::Scenario::prepare_observed(source, o, context, &|done, total| {
        routes.report(done, total)
    })
}

/// Prints warnings about a scenario on stderr.
pub(crate) fn warn(warnings: &[scenario::Warning]) {
    for w in warnings {
        eprintln!("{w}");
    }
}

fn bad(e: ScenarioError) -> anyhow::Error {
    BadInput(e.to_string()).into()
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run {
            scenario,
            map,
            start,
            goal,
            params,
            method,
            seed,
            agents,
            guidance,
            robot,
            perturb,
            out,
            threads,
            record_every,
            outputs,
            render,
            no_render,
            draw,
        } => {
            let o = Overrides {
                method,
                seed,
                agents,
                guidance,
                speeds: None,
                robot,
                start,
                goal,
            };
            let input = scenario
                .as_deref()
                .map(PathBuf::from)
                .filter(|p| p.is_file());
            let source = match map {
                Some(map) => {
                    let (Some(start), Some(goal)) = (start, goal) else {
                        return Err(BadInput(format!(
                            "--map {map}: a map run needs both --start X,Y and --goal X,Y\n  hint: e.g. `flockform run --map {map} --start 1.0,2.0 --goal 8.0,2.0` (metres, in the map's frame)"
                        ))
                        .into());
                    };
                    Source::Map { map, start, goal }
                }
                None => Source::Named {
                    arg: scenario.unwrap_or_else(|| scenario::DEFAULT_SCENARIO.to_string()),
                    params,
                    perturb,
                },
            };
            // Before preparing: route planning runs on the worker pool.
            set_threads(threads)?;
            let scenario::Prepared {
                scenario: sc, plan, ..
            } = prepared(&source, &o)?;
            refuse_contradictions(&outputs, draw.no_gif, no_render && !render)?;
            let mut outputs = output::run_outputs(&outputs)?;
            if no_render && !render {
                outputs.remove_pictures();
            }
            if draw.no_gif {
                outputs.remove("gif");
            }
            let draw = match outputs.any_picture() {
                true => {
                    let d = draw.options()?;
                    d.check_within(sc.time_limit_s()).map_err(BadInput)?;
                    d
                }
                false => Default::default(),
            };
            let out = out.unwrap_or_else(|| {
                PathBuf::from(format!(
                    "out/{}-{}-seed{}",
                    sc.name,
                    sc.method_label(),
                    sc.seed
                ))
            });
            let every = RunOptions {
                record_every,
                ..RunOptions::default()
            }
            .record_every_for(&sc);
            let inputs: Vec<&Path> = input.iter().map(PathBuf::as_path).collect();
            output::run(&sc, &plan, &out, every, &outputs, &draw, &inputs)
        }
        Command::Render {
            run_dir,
            outputs,
            draw,
        } => {
            refuse_contradictions(&outputs, draw.no_gif, false)?;
            let mut pictures = output::picture_outputs(&outputs)?;
            if draw.no_gif {
                pictures.remove("gif");
            }
            output::render(&run_dir, &pictures, &draw.options()?)
        }
        Command::Compare {
            scenario,
            map,
            pairs,
            pair_distance,
            agents,
            methods,
            seeds,
            first_seed,
            params,
            guidance,
            robot,
            randomize,
            perturb,
            speeds,
            out,
            threads,
        } => {
            set_threads(threads)?;
            if !(pair_distance.is_finite() && pair_distance > 0.0 && pair_distance <= 1e4) {
                return Err(BadInput(format!(
                    "--pair-distance {pair_distance} is out of range\n  hint: give a distance in metres in (0, 10000]"
                ))
                .into());
            }
            let map_pairs = map.as_ref().map(|m| {
                let n = agents.unwrap_or(flockform::scenario::Scenario::default().agents);
                flockform::experiment::pairs::MapPairs::new(m, pair_distance, n)
            });
            let spec = flockform::experiment::CompareSpec {
                scenario: scenario.or(map).unwrap_or_default(),
                params,
                randomize,
                perturb,
                methods,
                seeds: pairs.unwrap_or(seeds),
                first_seed,
                guidance,
                speeds,
                robot,
                agents,
                fields: Vec::new(),
                base: None,
                pairs: map_pairs,
            };
            let out = out.unwrap_or_else(|| {
                compare::default_out(&spec, &flockform::methods::method_names())
            });
            compare::compare(spec, &out)
        }
        Command::Sweep {
            action: Some(SweepAction::Merge { dirs, out, partial }),
            ..
        } => sweep::merge_cmd(&dirs, &out, partial),
        Command::Sweep {
            action: None,
            plan,
            out,
            shard,
            seeds,
            pictures,
            threads,
        } => {
            set_threads(threads)?;
            let plan = plan.unwrap_or_default();
            let shard = shard.unwrap_or_default();
            let out = out.unwrap_or_else(|| sweep::default_out(&plan, shard));
            sweep::sweep(&plan, &out, shard, seeds.map(|n| n as usize), pictures)
        }
        Command::Bench {
            scenario,
            params,
            agents,
            method,
            steps,
            threads,
            workload,
            json,
            child,
        } => {
            let (sc, plan) = match scenario {
                Some(arg) => {
                    let source = Source::Named {
                        arg,
                        params,
                        perturb: None,
                    };
                    let o = Overrides {
                        method,
                        agents,
                        ..Overrides::default()
                    };
                    let p = prepared(&source, &o)?;
                    (Some(p.scenario), Some(p.plan))
                }
                None => (None, None),
            };
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let threads =
                threads.unwrap_or_else(|| if cores > 1 { vec![1, cores] } else { vec![1] });
            if threads.contains(&0) {
                return Err(
                    BadInput("--threads: every thread count must be at least 1".into()).into(),
                );
            }
            if let Some(steps) = steps
                && (steps == 0 || steps > MAX_BENCH_STEPS)
            {
                return Err(BadInput(format!(
                    "--steps {steps} is out of range\n  hint: give 1–{MAX_BENCH_STEPS}; the default is 400"
                ))
                .into());
            }
            bench::run(bench::Args {
                scenario: sc,
                plan,
                workloads: workload,
                steps,
                threads,
                json,
                child,
            })
        }
        Command::Schema => {
            say_raw!("{}", scenario::json_schema_text());
            Ok(())
        }
        Command::Params { markdown } => {
            if markdown {
                say_raw!("{}", scenario::parameters_markdown());
            } else {
                say_raw!("{}", scenario::parameters_text());
            }
            Ok(())
        }
        Command::Map {
            map,
            unknown,
            agents,
            out,
        } => map::map_cmd(&map, unknown, agents, out),
        Command::Validate { file } if map::is_map_yaml(&file) => map::validate_map(&file),
        Command::Validate { file } => {
            // Problems are named by the file alone (no overrides here).
            let source = Source::Named {
                arg: file,
                params: Vec::new(),
                perturb: None,
            };
            let p = prepare_shown(&source, &Overrides::default(), None).map_err(bad)?;
            warn(&p.warnings);
            let (sc, label) = (&p.scenario, &p.label);
            let map = match &sc.world.loaded_map {
                Some(m) => {
                    let w = p.plan.world();
                    format!(
                        ", map {} × {} cells of {} m as {} rectangles",
                        m.width,
                        m.height,
                        m.meta.resolution,
                        w.grid_polygons()
                    )
                }
                None => String::new(),
            };
            say!(
                "{label}: ok ({} agents, method {}, {} obstacles{map})",
                sc.total_agents(),
                sc.method_label(),
                sc.world.obstacles.len()
            );
            Ok(())
        }
        Command::Scenarios { action: None } => {
            for b in scenario::catalog() {
                let default = if b.name == scenario::DEFAULT_SCENARIO {
                    " (default)"
                } else {
                    ""
                };
                say!("{:<12} {}{default}", b.name, b.description);
                for p in b.params {
                    say!(
                        "    {:<22} {} [{}] default {}, range [{}, {}]",
                        p.name,
                        p.doc.trim(),
                        p.unit,
                        p.default,
                        p.lo,
                        p.hi
                    );
                }
                for r in b.rules {
                    say!("    rule ({} + {}): {}", r.params[0], r.params[1], r.text);
                }
            }
            Ok(())
        }
        Command::Scenarios {
            action: Some(ScenariosAction::Show { name, params, seed }),
        } => {
            if scenario::generators::generator(&name).is_none()
                && params.is_empty()
                && seed.is_none()
                && let Some(b) = scenario::builtin(&name)
            {
                say_raw!("{}", b.source);
                return Ok(());
            }
            let sc = scenario::generate(&name, &params, seed.unwrap_or(1)).map_err(bad)?;
            let args: String = params
                .iter()
                .map(|(k, v)| format!(" --param {k}={v}"))
                .collect();
            let seed_arg = seed.map(|s| format!(" --seed {s}")).unwrap_or_default();
            say!("# {}", sc.description);
            say!("# generated by `flockform scenarios show {name}{args}{seed_arg}`");
            say_raw!("{}", sc.to_toml());
            Ok(())
        }
    }
}
