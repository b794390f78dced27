//! The headless command line: `check`, `map`, `run` and `forward`, for scripts and tests.
//! A thin front end over the library: parse arguments, call the engine, render a report.
//! Exit status 0 on success, 2 for invalid input, 1 for any other failure.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use clap::{Parser, Subcommand, ValueEnum};

use crate::bpa::{self, BpaParams};
use crate::map::{BuildControl, Map, MapProgress, build_map};
use crate::markov::Chain;
use crate::model::{Model, human_bytes};
use crate::report::{self, RunContext, fmt_number, fmt_probability, forward::ForwardContext};
use crate::scenario;

mod bench;
mod simulate;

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
pub enum Command {
    /// Open the interactive explorer (the default with no command): edit, run, browse.
    Tui {
        /// Scenario file (default: the embedded paper baseline).
        scenario: Option<PathBuf>,
        /// Keymap file merged over the default (default: ~/.config/ccmt/keymap.toml if present).
        #[arg(long, value_name = "FILE")]
        keymap: Option<PathBuf>,
    },
    /// Validate a scenario and print its cell counts, memory estimate and Top Event cells.
    Check { scenario: PathBuf },
    /// Build the cell-to-cell map and print its statistics.
    Map {
        scenario: PathBuf,
        #[arg(long, value_enum, default_value_t = MapFormat::Text)]
        format: MapFormat,
    },
    /// Build the map and run the BPA: the risk-significant sequences into the Top Event.
    Run {
        scenario: PathBuf,
        #[command(flatten)]
        analysis: AnalysisArgs,
        #[arg(long, value_enum, default_value_t = RunFormat::Text)]
        format: RunFormat,
        /// Write the report to this file (atomically) instead of standard output.
        #[arg(long, short, value_name = "FILE")]
        output: Option<PathBuf>,
        /// Ranked sequences to list; 0 lists all (default: 25 for text, all otherwise).
        #[arg(long, value_name = "N")]
        top: Option<usize>,
        /// Tree nodes to draw in text output; 0 draws all.
        #[arg(long, value_name = "N", default_value_t = 200)]
        tree_nodes: usize,
    },
    /// Timings of the hot loops: forward evolution, the BPA, map building.
    Bench {
        #[command(subcommand)]
        what: bench::BenchCommand,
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
    Forward {
        scenario: PathBuf,
        /// Number of time steps.
        #[arg(long, value_name = "N")]
        steps: usize,
        /// Report every N-th step (and the last).
        #[arg(long, value_name = "N", default_value_t = 1,
              value_parser = clap::value_parser!(u64).range(1..))]
        every: u64,
        /// The Top Event reported as `top_event` (default: the first one).
        #[arg(long, value_name = "NAME")]
        top_event: Option<String>,
        #[arg(long, value_enum, default_value_t = TableFormat::Text)]
        format: TableFormat,
        #[arg(long, short, value_name = "FILE")]
        output: Option<PathBuf>,
    },
    /// Monte Carlo of the continuous system: the probability of each Top Event by time, with
    /// 95 % intervals, to check the chain against.
    Simulate(simulate::SimulateArgs),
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

/// A failure with the exit status it maps to.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Invalid input: exit status 2.
    #[error("{0}")]
    Input(String),
    /// Anything else: exit status 1.
    #[error("{0}")]
    Failure(String),
    /// Ctrl-C or SIGTERM: exit status 130, nothing written.
    #[error("interrupted; nothing was written")]
    Interrupted,
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Failure(_) => 1,
            CliError::Interrupted => 130,
        }
    }
}

/// Set by Ctrl-C (SIGINT) or SIGTERM; every long computation of a command watches it.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Routes SIGINT and SIGTERM to `INTERRUPTED` (once per process).
pub fn catch_interrupts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
}

fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

impl From<scenario::ScenarioError> for CliError {
    fn from(e: scenario::ScenarioError) -> Self {
        CliError::Input(e.to_string())
    }
}

/// Runs a parsed command line. Output goes to `stdout`; progress and warnings to stderr.
pub fn run(cli: Cli) -> Result<(), CliError> {
    let pool = match cli.threads {
        Some(0) => return Err(CliError::Input("--threads must be at least 1".into())),
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| CliError::Failure(format!("cannot start {n} threads: {e}")))?,
        ),
        None => None,
    };
    let session = Session {
        progress: !cli.quiet && std::io::stderr().is_terminal(),
        quiet: cli.quiet,
        cache: if cli.no_cache {
            None
        } else {
            cli.cache_dir
                .clone()
                .or_else(crate::map::cache::default_dir)
        },
    };
    let command = match cli.command {
        None => {
            return crate::tui::run(None, None, session.cache.clone());
        }
        Some(Command::Tui { scenario, keymap }) => {
            // The explorer's jobs run on their own threads and use the global pool, so the
            // thread count is set there.
            if let Some(n) = cli.threads {
                let _ = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build_global();
            }
            return crate::tui::run(
                scenario.as_deref(),
                keymap.as_deref(),
                session.cache.clone(),
            );
        }
        Some(command) => command,
    };
    let work = || execute(command, &session);
    match pool {
        Some(pool) => pool.install(work),
        None => work(),
    }
}

/// What every command of one invocation shares.
#[derive(Debug, Clone)]
pub struct Session {
    /// Show progress on stderr.
    pub progress: bool,
    /// No notes on stderr.
    pub quiet: bool,
    /// The map cache's directory, unless `--no-cache`.
    pub cache: Option<PathBuf>,
}

/// Runs a headless command: computes, then writes its report (only once the work is done, so
/// an interrupted run writes nothing).
fn execute(command: Command, session: &Session) -> Result<(), CliError> {
    let progress = session.progress;
    match command {
        Command::Tui { .. } => Err(CliError::Failure(
            "the explorer is not a headless command".into(),
        )),
        Command::Simulate(args) => simulate::execute(args, progress),
        Command::Check { scenario } => {
            let model = scenario::load(&scenario)?;
            write_out(None, &mut |w| w.write_all(check_text(&model).as_bytes()))
        }
        Command::Map { scenario, format } => {
            let model = scenario::load(&scenario)?;
            let (map, cached) = build(&model, session)?;
            let text = match format {
                MapFormat::Text => map_text(&model, &map, cached),
                MapFormat::Json => pretty(&map_json(&model, &map, cached)),
            };
            write_out(None, &mut |w| w.write_all(text.as_bytes()))
        }
        Command::Run {
            scenario,
            analysis,
            format,
            output,
            top,
            tree_nodes,
        } => {
            let model = scenario::load(&scenario)?;
            let params = bpa_params(&model, &analysis)?;
            let (map, _) = build(&model, session)?;
            let chain = Chain::new(&map, &model.transitions, &model.top_events)
                .map_err(|e| CliError::Failure(e.to_string()))?;
            let tree = bpa::search(&chain, params, Some(&INTERRUPTED));
            if interrupted() {
                return Err(CliError::Interrupted);
            }
            let top = top.unwrap_or(if format == RunFormat::Text { 25 } else { 0 });
            let ctx = RunContext {
                model: &model,
                chain: &chain,
                tree: &tree,
                top,
                tree_nodes,
            };
            let format = match format {
                RunFormat::Text => report::RunFormat::Text,
                RunFormat::Json => report::RunFormat::Json,
                RunFormat::Csv => report::RunFormat::Csv,
                RunFormat::Dot => report::RunFormat::Dot,
            };
            write_out(output.as_deref(), &mut |w| {
                report::write_run(&ctx, format, w)
            })?;
            match &tree.stop {
                None => Ok(()),
                Some(stop) => Err(CliError::Failure(format!(
                    "{stop}; the report holds what was found"
                ))),
            }
        }
        Command::Bench { what } => bench::execute(what),
        Command::Export {
            scenario,
            format,
            output,
            top_event,
        } => {
            let model = scenario::load(&scenario)?;
            let event = match &top_event {
                None => 0,
                Some(name) => top_event_index(&model, name)?,
            };
            let (map, _) = build(&model, session)?;
            let chain = Chain::new(&map, &model.transitions, &model.top_events)
                .map_err(|e| CliError::Failure(e.to_string()))?;
            let exported = crate::export::ExportedChain::new(&chain, &model.initial_cells, event);
            if interrupted() {
                return Err(CliError::Interrupted);
            }
            export(&exported, &model.name, format, &output)
        }
        Command::Forward {
            scenario,
            steps,
            every,
            top_event,
            format,
            output,
        } => {
            let model = scenario::load(&scenario)?;
            let selected = match &top_event {
                None => 0,
                Some(name) => top_event_index(&model, name)?,
            };
            let (map, _) = build(&model, session)?;
            let chain = Chain::new(&map, &model.transitions, &model.top_events)
                .map_err(|e| CliError::Failure(e.to_string()))?;
            let evolution = chain.forward_until(&model.initial, steps, Some(&INTERRUPTED));
            if interrupted() {
                return Err(CliError::Interrupted);
            }
            let last = evolution.last().map_or(0, |s| s.k);
            let evolution: Vec<_> = evolution
                .into_iter()
                .filter(|s| (s.k as u64).is_multiple_of(every) || s.k == last)
                .collect();
            let ctx = ForwardContext {
                scenario: &model.name,
                top_events: model.top_events.iter().map(|t| t.name.clone()).collect(),
                selected,
                sink_names: chain.sink_names(),
                dt: model.dt_in_unit(),
                unit: model.time_unit.symbol(),
                steps: &evolution,
            };
            let text = match format {
                TableFormat::Text => report::forward::text(&ctx),
                TableFormat::Json => pretty(&report::forward::json(&ctx)),
                TableFormat::Csv => report::forward::csv(&ctx)
                    .map_err(|e| CliError::Failure(format!("cannot write CSV: {e}")))?,
            };
            write_out(output.as_deref(), &mut |w| w.write_all(text.as_bytes()))
        }
    }
}

fn top_event_index(model: &Model, name: &str) -> Result<usize, CliError> {
    model.top_event_index(name).ok_or_else(|| {
        let names: Vec<String> = model
            .top_events
            .iter()
            .map(|t| format!("`{}`", t.name))
            .collect();
        CliError::Input(format!(
            "--top-event: the scenario has no Top Event named `{name}` (valid: {})",
            names.join(", ")
        ))
    })
}

/// The scenario's analysis settings with the command line's overrides, checked as the
/// scenario's own are.
fn bpa_params(model: &Model, args: &AnalysisArgs) -> Result<BpaParams, CliError> {
    let a = model.analysis;
    let depth = match args.depth {
        None => a.depth,
        Some(d) if (1..=i64::from(u16::MAX)).contains(&d) => d as usize,
        Some(d) => {
            return Err(CliError::Input(format!(
                "--depth {d} is not valid; the search depth is a whole number of steps from 1 to {}",
                u16::MAX
            )));
        }
    };
    let truncation = match args.truncation {
        None => a.truncation,
        Some(e) if e > 0.0 && e <= 1.0 => e,
        Some(e) => {
            return Err(CliError::Input(format!(
                "--truncation {e} must lie in (0, 1]"
            )));
        }
    };
    let node_cap = match args.node_cap {
        None => a.node_cap,
        Some(0) => return Err(CliError::Input("--node-cap must be at least 1".into())),
        Some(n) => n,
    };
    let event = match &args.top_event {
        None => 0,
        Some(name) => top_event_index(model, name)?,
    };
    Ok(BpaParams {
        event,
        depth,
        truncation,
        node_cap,
    })
}

/// The model's map: from the cache when it holds a sound one for these inputs, else built
/// (with a progress line on stderr when asked) and cached. The flag says whether it was cached.
fn build(model: &Model, session: &Session) -> Result<(Map, bool), CliError> {
    use crate::map::cache::{self, CacheMiss};
    if let Some(dir) = &session.cache {
        match cache::load(dir, model) {
            Ok(map) => return Ok((map, true)),
            Err(CacheMiss::Absent) => {}
            Err(miss) => {
                if !session.quiet {
                    eprintln!("note: {miss}");
                }
            }
        }
    }
    let map = build_fresh(model, session.progress)?;
    if let Some(dir) = &session.cache
        && let Err(e) = cache::save(dir, model, &map)
        && !session.quiet
    {
        eprintln!("warning: the map was not cached in {}: {e}", dir.display());
    }
    Ok((map, false))
}

fn build_fresh(model: &Model, progress: bool) -> Result<Map, CliError> {
    let bar = progress.then(|| {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.enable_steady_tick(Duration::from_millis(100));
        bar.set_message("mapping…");
        bar
    });
    let report = |p: &MapProgress| {
        if let Some(bar) = &bar {
            bar.set_message(format!(
                "mapping: level {}, {} of {} cells, {} samples, {:.0} samples/s",
                p.level,
                p.cells_done,
                p.cells_known,
                p.samples_done,
                p.samples_per_second()
            ));
        }
    };
    let control = BuildControl {
        cancel: Some(&INTERRUPTED),
        progress: Some(&report),
        max_cells: None,
    };
    let result = build_map(&model.map_request(), &control, None);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    result.map_err(|e| match e {
        crate::map::MapError::Cancelled => CliError::Interrupted,
        e => CliError::Failure(e.to_string()),
    })
}

fn pretty(value: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("JSON values serialize");
    s.push('\n');
    s
}

/// Writes an exported chain in a format, atomically (each file of PRISM's three too).
fn export(
    chain: &crate::export::ExportedChain,
    title: &str,
    format: ExportFormat,
    output: &Path,
) -> Result<(), CliError> {
    use crate::export::{drn, prism, umb};
    let fail = |path: &Path, e: std::io::Error| {
        CliError::Failure(format!("cannot write {}: {e}", path.display()))
    };
    match format {
        ExportFormat::Umb => {
            crate::fsutil::write_atomic_with(output, |w| umb::write(chain, title, w))
                .map_err(|e| fail(output, e))
        }
        ExportFormat::Drn => {
            crate::fsutil::write_atomic_with(output, |w| drn::write(chain, title, w))
                .map_err(|e| fail(output, e))
        }
        ExportFormat::Prism => {
            let stem = match output.extension().and_then(|e| e.to_str()) {
                Some("tra" | "lab" | "sta") => output.with_extension(""),
                _ => output.to_path_buf(),
            };
            type Writer = fn(&crate::export::ExportedChain, &mut dyn Write) -> std::io::Result<()>;
            let writers: [(&str, Writer); 3] = [
                ("tra", prism::write_tra),
                ("lab", prism::write_lab),
                ("sta", prism::write_sta),
            ];
            for (extension, write) in writers {
                let path = stem.with_extension(extension);
                crate::fsutil::write_atomic_with(&path, |w| write(chain, w))
                    .map_err(|e| fail(&path, e))?;
            }
            Ok(())
        }
    }
}

/// Writes to stdout, or atomically to a file: a temporary file in the same directory, then a
/// rename, so a reader never sees half a report and a failure leaves the old file as it was.
fn write_out(
    output: Option<&Path>,
    fill: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), CliError> {
    match output {
        None => {
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            fill(&mut out)
                .and_then(|()| out.flush())
                .or_else(|e| {
                    // A closed pipe (`ccmt run … | head`) is not a failure of ccmt.
                    if e.kind() == std::io::ErrorKind::BrokenPipe {
                        Ok(())
                    } else {
                        Err(e)
                    }
                })
                .map_err(|e| CliError::Failure(format!("cannot write the output: {e}")))
        }
        Some(path) => crate::fsutil::write_atomic_with(path, |w| fill(w))
            .map_err(|e| CliError::Failure(format!("cannot write {}: {e}", path.display()))),
    }
}

fn check_text(model: &Model) -> String {
    use std::fmt::Write as _;
    let s = &model.space;
    let mut out = String::new();
    let _ = writeln!(out, "Scenario     {}  ({})", model.name, model.origin);
    if !model.description.is_empty() {
        let _ = writeln!(out, "             {}", model.description);
    }
    let _ = writeln!(out, "System       {}", model.system_kind);
    let _ = writeln!(out, "Variables    {}", s.variables.len());
    for v in &s.variables {
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", v.unit)
        };
        let _ = writeln!(
            out,
            "  {:<10} {:<16} [{}, {}){unit} in {} cells of {}",
            v.name,
            v.label,
            fmt_number(v.lower),
            fmt_number(v.upper),
            v.cells,
            fmt_number(v.width())
        );
    }
    for m in &s.modes {
        let _ = writeln!(out, "Mode         {}: {}", m.name, m.values.join(", "));
    }
    for (c, comp) in s.components.iter().zip(&model.components) {
        let how = match &comp.source {
            crate::model::MatrixSource::PerStep => "per-step probabilities".to_string(),
            crate::model::MatrixSource::Rates { unit, .. } => {
                format!("rates per {} converted over dt", unit.symbol())
            }
        };
        let _ = writeln!(
            out,
            "Component    {} ({}): {}",
            c.name,
            how,
            c.values.join(", ")
        );
        for (i, from) in c.values.iter().enumerate() {
            let row: Vec<String> = comp
                .matrix
                .row(i)
                .iter()
                .map(|&p| fmt_probability(p))
                .collect();
            let _ = writeln!(out, "  {from:<20} {}", row.join("  "));
        }
    }
    let _ = writeln!(
        out,
        "Cells        {} regular cells ({} regions × {} configurations), {} sinks per configuration",
        s.regular_cells(),
        s.regular_regions(),
        s.configs(),
        s.sink_count()
    );
    let _ = writeln!(
        out,
        "Time step    {} {} ({} s)",
        fmt_number(model.dt_in_unit()),
        model.time_unit.symbol(),
        fmt_number(model.dt)
    );
    let q = match &model.quadrature {
        crate::map::Quadrature::Grid { points } => {
            let p: Vec<String> = points.iter().map(ToString::to_string).collect();
            format!("grid {}", p.join("×"))
        }
        crate::map::Quadrature::Random { count, seed } => format!("{count} random (seed {seed})"),
    };
    let _ = writeln!(
        out,
        "Quadrature   {q}: {} points per cell",
        model.quadrature.samples_per_cell()
    );
    let extent = match model.extent {
        crate::map::Extent::Reachable => format!(
            "reachable from {} initial cell{}",
            model.initial.len(),
            if model.initial.len() == 1 { "" } else { "s" }
        ),
        crate::map::Extent::Full => "every regular cell".to_string(),
    };
    let _ = writeln!(out, "Map extent   {extent}");
    for &(cell, p) in &model.initial {
        let _ = writeln!(
            out,
            "  initial    {}  probability {}",
            s.vector(cell),
            fmt_probability(p)
        );
    }
    let m = model.memory_estimate();
    let _ = writeln!(
        out,
        "Memory       {} for a map of every cell ({} cells, about {} transitions each){}",
        human_bytes(m.bytes),
        m.cells,
        m.transitions_per_cell,
        if model.extent == crate::map::Extent::Reachable {
            "; the reachable map is at most this"
        } else {
            ""
        }
    );
    for e in &model.top_events {
        let _ = writeln!(
            out,
            "Top Event    {}: {} regular cells, {} sink cells",
            e.name,
            e.regular_cell_count(),
            e.sink_cell_count()
        );
        if let Some(ranges) = &e.partitions {
            for (v, &(a, b)) in s.variables.iter().zip(ranges) {
                if a != 0 || b + 1 != v.cells {
                    let (lo, _) = v.range(a);
                    let (_, hi) = v.range(b);
                    let _ = writeln!(
                        out,
                        "  {:<10} cells {}..{} ([{}, {}))",
                        v.name,
                        a + 1,
                        b + 1,
                        fmt_number(lo),
                        fmt_number(hi)
                    );
                }
            }
        }
        for &sink in &e.sinks {
            let name = crate::space::sink_name(s, s.region_kind(sink)).unwrap_or_default();
            let _ = writeln!(out, "  sink       {name}");
        }
    }
    let a = model.analysis;
    let _ = writeln!(
        out,
        "Analysis     depth {}, truncation {}, node cap {}, chart horizon {} steps",
        a.depth,
        fmt_probability(a.truncation),
        a.node_cap,
        a.horizon
    );
    out.push_str("OK\n");
    out
}

fn map_text(model: &Model, map: &Map, cached: bool) -> String {
    let st = &map.stats;
    format!(
        "Scenario            {}\nFrom the cache      {}\nCells mapped        {}\nTransitions         {}\nRegions in table    {}\nSamples per cell    {}\nSamples             {}\nNumerical failures  {}\nSink arrivals       {}\nBFS levels          {}\nSeconds             {:.3}\nSamples per second  {:.0}\nThreads             {}\nMemory              {}\n",
        model.name,
        if cached {
            "yes (figures of the build that made it)"
        } else {
            "no"
        },
        st.cells_mapped,
        st.transitions,
        map.region_count(),
        map.samples_per_cell(),
        st.samples,
        st.numerical_failures,
        st.sink_arrivals,
        st.levels,
        st.seconds,
        st.samples_per_second(),
        st.threads,
        human_bytes(map.memory_bytes() as u64),
    )
}

fn map_json(model: &Model, map: &Map, cached: bool) -> serde_json::Value {
    let st = &map.stats;
    serde_json::json!({
        "scenario": model.name,
        "cached": cached,
        "cells_mapped": st.cells_mapped,
        "transitions": st.transitions,
        "regions": map.region_count(),
        "samples_per_cell": map.samples_per_cell(),
        "samples": st.samples,
        "numerical_failures": st.numerical_failures,
        "sink_arrivals": st.sink_arrivals,
        "levels": st.levels,
        "seconds": st.seconds,
        "samples_per_second": st.samples_per_second(),
        "threads": st.threads,
        "memory_bytes": map.memory_bytes(),
    })
}
