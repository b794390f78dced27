//! The command line's grammar: global options, the commands and their arguments (clap).

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use crate::exit::ExitError;

#[derive(Debug, Parser)]
#[command(
    name = "ccmt",
    version,
    about = "Markov/CCMT and the Backtracking Process Algorithm: which fault sequences lead a dynamic system into its Top Event",
    long_about = None,
)]
pub struct Cli {
    /// Worker threads for map building (default: one per core).
    #[arg(long, global = true, value_name = "N")]
    pub threads: Option<usize>,
    /// No progress display on stderr.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Where built maps are cached (default: $XDG_CACHE_HOME/ccmt or ~/.cache/ccmt).
    #[arg(long, global = true, value_name = "DIR")]
    pub cache_dir: Option<PathBuf>,
    /// Neither read nor write the map cache.
    #[arg(long, global = true)]
    pub no_cache: bool,
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once per process
pub enum Command {
    /// Open the interactive explorer (the default with no command): edit, run, browse.
    Tui {
        /// Scenario file (default: the embedded paper baseline).
        scenario: Option<PathBuf>,
        /// Keymap file merged over the default (default: ~/.config/ccmt/keymap.toml if present).
        #[arg(long, value_name = "FILE")]
        keymap: Option<PathBuf>,
    },
    #[command(flatten)]
    Headless(Headless),
}

/// The commands that run without a terminal (`cli::run`).
#[derive(Debug, Subcommand)]
pub enum Headless {
    /// Validate a scenario and print its cell counts, memory estimate and Top Event cells.
    Check { scenario: PathBuf },
    /// Build the cell-to-cell map and print its statistics.
    Map {
        scenario: PathBuf,
        #[arg(long, value_enum, default_value_t = MapFormat::Text)]
        format: MapFormat,
        /// Build only shard I of N (0-based) of the map and write it into -o DIR, for
        /// `ccmt merge DIR` to join.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// The directory a shard's file is written to (with --shard).
        #[arg(long, short, value_name = "DIR", requires = "shard")]
        output: Option<PathBuf>,
    },
    /// Join the shards in DIR (`ccmt map --shard`) into the map a single build gives, cache it,
    /// and print its statistics.
    Merge {
        dir: PathBuf,
        /// The scenario (default: the file the shards were built from).
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
        #[arg(long, value_enum, default_value_t = MapFormat::Text)]
        format: MapFormat,
    },
    /// Write a Slurm array job that builds the map in N shards and a merge job after it.
    Slurm(SlurmArgs),
    /// Build the map and run the BPA: the risk-significant sequences into the Top Event.
    Run(RunArgs),
    /// The risk-significant scenarios: P(Top Event within the mission time) split exactly by
    /// the last component change into classes (the change, its time, where it happens), each
    /// with its fatality, delay and heaviest sequences.
    Scenarios(ScenariosArgs),
    /// Timings of the hot loops: forward evolution, the BPA, map building.
    Bench {
        #[command(subcommand)]
        what: super::bench::BenchCommand,
    },
    /// Write the mapped chain (q, with the Top Event and sinks absorbing) for a model checker.
    Export {
        scenario: PathBuf,
        #[arg(long, value_enum)]
        format: ExportFormat,
        /// The file to write (for prism: the stem of the .tra, .lab and .sta files).
        #[arg(long, short, value_name = "PATH")]
        output: PathBuf,
        /// The Top Event labelled `top_event` (default: the first one).
        #[arg(long, value_name = "NAME")]
        top_event: Option<String>,
    },
    /// Forward evolution: the probability in the Top Event and in each sink, step by step.
    Forward(ForwardArgs),
    /// Monte Carlo of the continuous system: the probability of each Top Event by time, with
    /// 95 % intervals, to check the chain against.
    Simulate(super::simulate::SimulateArgs),
    /// Split the cells where the weight of the Top Event lives, round after round, until
    /// P(Top Event within the mission time) and the best sequences' weights converge; write the
    /// refined scenario.
    Refine(RefineArgs),
}

/// The arguments of `ccmt run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    pub scenario: PathBuf,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    #[arg(long, value_enum, default_value_t = RunFormat::Text)]
    pub format: RunFormat,
    /// Write the report to this file (atomically) instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Ranked sequences to list; 0 lists all (default: 25 for text, all otherwise).
    #[arg(long, value_name = "N")]
    pub top: Option<usize>,
    /// Tree nodes to draw in text output; 0 draws all.
    #[arg(long, value_name = "N", default_value_t = 200)]
    pub tree_nodes: usize,
    /// Mission time of the weights: whole steps (90) or a time with its unit ("60 s")
    /// (overrides analysis.mission_time).
    #[arg(long, value_name = "T")]
    pub mission_time: Option<String>,
    /// Rank the sequences by weight (from the initial state, within the mission time) or by
    /// path probability (given a start in the first cell).
    #[arg(long, value_enum, default_value_t = RankBy::Weight)]
    pub rank: RankBy,
    /// List only sequences with a component change between their cells.
    #[arg(long)]
    pub with_events: bool,
    /// List only sequences whose first cell has this component state (repeatable).
    #[arg(long, value_name = "NAME=STATE")]
    pub start_config: Vec<String>,
    /// Sample the uncertain failure data N times and report the mean and 5/50/95 % points of
    /// P(Top Event within the mission time) and of the listed sequences' weights.
    #[arg(long, value_name = "N")]
    pub uncertainty: Option<usize>,
    /// Seed of the uncertainty samples: the same seed gives the same figures on any thread
    /// count.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Leave out the importance measures of the component events.
    #[arg(long)]
    pub no_importance: bool,
    /// Leave out the scenario classes (P(Top Event within the mission time) split by the last
    /// component change; `ccmt scenarios` lists them in full).
    #[arg(long)]
    pub no_scenarios: bool,
    #[command(flatten)]
    pub confirm: ConfirmArgs,
}

/// `ccmt scenarios`.
#[derive(Debug, Clone, clap::Args)]
pub struct ScenariosArgs {
    pub scenario: PathBuf,
    #[arg(long, value_enum, default_value_t = TableFormat::Text)]
    pub format: TableFormat,
    /// Write the report to this file (atomically) instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Classes to list; 0 lists all (default: 20 for text, all otherwise).
    #[arg(long, value_name = "N")]
    pub top: Option<usize>,
    /// Member sequences to list per listed class (the heaviest, found exactly); 0 skips the
    /// search for them.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub sequences: usize,
    /// Mission time: whole steps (90) or a time with its unit ("60 s") (overrides
    /// analysis.mission_time).
    #[arg(long, value_name = "T")]
    pub mission_time: Option<String>,
    /// Which Top Event (default: the first one).
    #[arg(long, value_name = "NAME")]
    pub top_event: Option<String>,
    /// Write the fatality map (the probability of the Top Event within the remaining mission
    /// from each cell if nothing else changes) to FILE: a picture (.svg, .png), or its cells
    /// (.csv) or cells and contour (.json).
    #[arg(long, value_name = "FILE")]
    pub fatality_map: Option<PathBuf>,
    /// The configuration of the fatality map, as the component states that differ from the
    /// initial configuration (NAME=STATE, repeatable; default: the change of the most probable
    /// class applied to the initial configuration).
    #[arg(long, value_name = "NAME=STATE")]
    pub fatality_of: Vec<String>,
    /// The remaining mission of the fatality map: whole steps or a time with its unit
    /// (default: the mission time).
    #[arg(long, value_name = "T")]
    pub fatality_horizon: Option<String>,
    /// The level whose contour the fatality map draws, in (0, 1).
    #[arg(long, value_name = "L", default_value_t = 0.5)]
    pub fatality_level: f64,
    /// Confirm every class by RUNS simulations of the continuous system from the initial
    /// state, each run that enters the Top Event credited to the class of its last component
    /// change.
    #[arg(long, value_name = "RUNS")]
    pub confirm: Option<u64>,
    /// Failure bias of the runs (default: about half a component change per run over the
    /// mission).
    #[arg(long, value_name = "F", conflicts_with = "confirm_steer")]
    pub confirm_bias: Option<f64>,
    /// Steer the runs' fault times and kinds by the chain's own fault terms (importance
    /// sampling with the exact likelihood ratio: unbiased, more hits per class).
    #[arg(long)]
    pub confirm_steer: bool,
    /// A chain figure within this factor of the interval is confirmed; above it, an artifact.
    #[arg(long, value_name = "F", default_value_t = 3.0)]
    pub confirm_factor: f64,
    /// Fewer hits leave a class inconclusive.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub confirm_min_hits: u64,
    /// Seed of the runs: the same seed gives the same figures on any thread count.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub confirm_seed: u64,
}

/// Confirmation by the continuous system (`run` and `forward`).
#[derive(Debug, Clone, clap::Args)]
pub struct ConfirmArgs {
    /// Confirm the listed sequences (or the forward curve) by RUNS simulations of the
    /// continuous system: from the first cell of each sequence, and from the initial state.
    #[arg(long, value_name = "RUNS")]
    pub confirm: Option<u64>,
    /// Failure bias of the runs from the initial state (default: about half a component change
    /// per run over the mission).
    #[arg(long, value_name = "F")]
    pub confirm_bias: Option<f64>,
    /// A chain figure within this factor of the interval is confirmed; above it, an artifact.
    #[arg(long, value_name = "F", default_value_t = 3.0)]
    pub confirm_factor: f64,
    /// Fewer hits leave a check inconclusive.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub confirm_min_hits: u64,
    /// Warn when artifacts carry more than this share of the judged sequences' weight.
    #[arg(long, value_name = "SHARE", default_value_t = 0.1)]
    pub confirm_warn: f64,
    /// Seed of the confirmation runs.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub confirm_seed: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RankBy {
    Weight,
    Path,
}

/// The arguments of `ccmt refine`.
#[derive(Debug, Clone, clap::Args)]
pub struct RefineArgs {
    pub scenario: PathBuf,
    /// Where the refined scenario is written (atomically).
    #[arg(long, short, value_name = "FILE")]
    pub output: PathBuf,
    /// Mission time of P(Top Event within T) and of the weights: whole steps or a time with its
    /// unit (default: the scenario's).
    #[arg(long, value_name = "T")]
    pub mission_time: Option<String>,
    /// Converged when P(TE within T) and the best weights change by less than this, relative.
    #[arg(long, value_name = "X", default_value_t = 0.05)]
    pub tolerance: f64,
    /// How many of the best sequences' weights must converge.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub compare: usize,
    /// Split the fewest partitions of a variable that carry this share of its weight.
    #[arg(long, value_name = "SHARE", default_value_t = 0.9)]
    pub share: f64,
    /// Never split a cell below this fraction of the variable's narrowest original cell.
    #[arg(long, value_name = "FRACTION", default_value_t = 1.0 / 16.0)]
    pub least_width: f64,
    /// The variables that may be split (names, comma-separated; default: those with more than
    /// one cell).
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub variables: Option<Vec<String>>,
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub max_rounds: usize,
    /// Cells the refined space may have (regions × configurations).
    #[arg(long, value_name = "N", default_value_t = 2_000_000)]
    pub max_cells: u64,
    /// Seconds after which no new round starts.
    #[arg(long, value_name = "S", default_value_t = 120.0)]
    pub max_seconds: f64,
    #[arg(long, value_enum, default_value_t = MapFormat::Text)]
    pub format: MapFormat,
}

/// The arguments of `ccmt forward`.
#[derive(Debug, Clone, clap::Args)]
pub struct ForwardArgs {
    pub scenario: PathBuf,
    /// Number of time steps.
    #[arg(long, value_name = "N")]
    pub steps: usize,
    /// Report every N-th step (and the last).
    #[arg(long, value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub every: u64,
    /// The Top Event reported as `top_event` (default: the first one).
    #[arg(long, value_name = "NAME")]
    pub top_event: Option<String>,
    #[arg(long, value_enum, default_value_t = TableFormat::Text)]
    pub format: TableFormat,
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub confirm: ConfirmArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    /// The unified Markov binary format (Storm, PRISM): a tar of index.json and arrays.
    Umb,
    /// Storm's explicit DRN text format.
    Drn,
    /// PRISM's explicit files: OUTPUT.tra, OUTPUT.lab and OUTPUT.sta.
    Prism,
}

#[derive(Debug, Clone, clap::Args)]
pub struct AnalysisArgs {
    /// Search depth K in time steps (overrides analysis.depth).
    #[arg(long, value_name = "K")]
    pub depth: Option<i64>,
    /// Truncation ε in (0, 1] (overrides analysis.truncation).
    #[arg(long, value_name = "EPS")]
    pub truncation: Option<f64>,
    /// What ε applies to: a sequence's path probability from its first cell (the paper's
    /// rule), or its weight from the initial state within the mission time (overrides
    /// analysis.truncate_by).
    #[arg(long, value_name = "RULE", value_parser = ["path", "weight"])]
    pub truncate_by: Option<String>,
    /// Most tree nodes (overrides analysis.node_cap).
    #[arg(long, value_name = "N")]
    pub node_cap: Option<u64>,
    /// Which Top Event to search back from (default: the first one).
    #[arg(long, value_name = "NAME")]
    pub top_event: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MapFormat {
    Text,
    Json,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RunFormat {
    Text,
    Json,
    Csv,
    Dot,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TableFormat {
    Text,
    Json,
    Csv,
}

/// What every command of one invocation shares.
#[derive(Debug, Clone)]
pub struct Globals {
    /// Show progress on stderr.
    pub progress: bool,
    /// No notes on stderr.
    pub quiet: bool,
    /// The map cache's directory, unless `--no-cache`.
    pub cache: Option<PathBuf>,
}

impl Cli {
    /// The global options, checked.
    pub fn globals(&self) -> Result<Globals, ExitError> {
        if self.threads == Some(0) {
            return Err(ExitError::Input("--threads must be at least 1".into()));
        }
        if let Some(n) = self.threads {
            super::limits::check_threads(n)?;
        }
        Ok(Globals {
            progress: !self.quiet && std::io::stderr().is_terminal(),
            quiet: self.quiet,
            cache: if self.no_cache {
                None
            } else {
                self.cache_dir
                    .clone()
                    .or_else(ccmt_engine::map::cache::default_dir)
            },
        })
    }
}

/// The arguments of `ccmt slurm`.
#[derive(Debug, Clone, clap::Args)]
pub struct SlurmArgs {
    pub scenario: PathBuf,
    /// Shards: tasks of the array job.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub shards: u32,
    /// Directory of the scripts, the shards and the logs, on a file system every node sees
    /// (default: SCENARIO's stem with `.shards`, in the current directory).
    #[arg(long, short, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Slurm partition of both jobs (sbatch --partition).
    #[arg(long, value_name = "NAME")]
    pub partition: Option<String>,
    /// Account charged for both jobs (sbatch --account).
    #[arg(long, value_name = "NAME")]
    pub account: Option<String>,
    /// Time limit of each shard task (sbatch --time, e.g. 30 or 1:00:00).
    #[arg(long, value_name = "TIME")]
    pub time: Option<String>,
    /// CPUs of each shard task (sbatch --cpus-per-task); the task maps on that many threads.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub cpus_per_task: Option<u32>,
    /// Memory of each shard task (sbatch --mem, e.g. 4G).
    #[arg(long, value_name = "SIZE")]
    pub mem: Option<String>,
    /// At most this many shard tasks running at once (the array's `%N` throttle).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub max_running: Option<u32>,
    /// Time limit of the merge job (default: --time).
    #[arg(long, value_name = "TIME")]
    pub merge_time: Option<String>,
    /// Memory of the merge job (default: --mem).
    #[arg(long, value_name = "SIZE")]
    pub merge_mem: Option<String>,
    /// Any other sbatch option for both jobs, e.g. --sbatch=--qos=debug (repeatable).
    #[arg(long = "sbatch", value_name = "OPTION", allow_hyphen_values = true)]
    pub sbatch: Vec<String>,
    /// Submit the jobs right away (runs DIR/submit.sh).
    #[arg(long)]
    pub submit: bool,
}
