//! A map built in shards: `ccmt map SCENARIO --shard I/N -o DIR` simulates one share of the
//! cells and writes it into DIR; `ccmt merge DIR` checks and joins the shards into the map a
//! single build gives, and caches it, so that `run`, `forward` and `export` read it from there.

use std::path::{Path, PathBuf};

use ccmt_engine::map::merge::{self, MergeError};
use ccmt_engine::map::shard::{Shard, build_shard};
use ccmt_engine::map::{BuildControl, MapError, cache, shard_file};
use ccmt_engine::model;
use ccmt_engine::report;
use ccmt_engine::resources::human_bytes;

use super::output::{pretty, write_out};
use super::{Globals, MapFormat};
use crate::exit::ExitError;
use crate::interrupt::INTERRUPTED;

/// `ccmt map SCENARIO --shard I/N -o DIR`.
pub fn map_shard(
    scenario: &Path,
    shard: &str,
    output: Option<&Path>,
    format: MapFormat,
) -> Result<(), ExitError> {
    let shard: Shard = shard
        .parse()
        .map_err(|e| ExitError::Input(format!("--shard: {e}")))?;
    let Some(dir) = output else {
        return Err(ExitError::Input(
            "--shard needs -o DIR: the directory the shard's file is written to".into(),
        ));
    };
    let model = model::load(scenario)?;
    // The merge finds the scenario through the shards, from whatever directory it runs in.
    let absolute = std::fs::canonicalize(scenario).unwrap_or_else(|_| scenario.to_path_buf());
    let control = BuildControl {
        cancel: Some(&INTERRUPTED),
        ..BuildControl::default()
    };
    let rows = build_shard(&model.map_request(), &control, shard).map_err(|e| match e {
        MapError::Cancelled => ExitError::Interrupted,
        e => ExitError::Failure(e.to_string()),
    })?;
    let path = shard_file::write(dir, &model.map_identity(), &absolute, &rows).map_err(|e| {
        ExitError::Failure(format!(
            "cannot write the shard into {}: {e}",
            dir.display()
        ))
    })?;
    let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
    let st = &rows.stats;
    let text = match format {
        MapFormat::Text => format!(
            "Scenario            {}\nShard               {shard}\nCells simulated     {}\nSamples             {}\nNumerical failures  {}\nSink arrivals       {}\nSeconds             {:.3}\nThreads             {}\nFile                {} ({})\n",
            model.name,
            st.cells_mapped,
            st.samples,
            st.numerical_failures,
            st.sink_arrivals,
            st.seconds,
            st.threads,
            path.display(),
            human_bytes(bytes),
        ),
        MapFormat::Json => pretty(&serde_json::json!({
            "scenario": model.name,
            "shard": shard.index,
            "shards": shard.count,
            "cells_simulated": st.cells_mapped,
            "samples": st.samples,
            "numerical_failures": st.numerical_failures,
            "sink_arrivals": st.sink_arrivals,
            "seconds": st.seconds,
            "threads": st.threads,
            "file": path.display().to_string(),
            "file_bytes": bytes,
        })),
    };
    write_out(None, &mut |w| w.write_all(text.as_bytes()))
}

/// `ccmt merge DIR`: prints the joined map's report as `ccmt map` would.
pub fn merge(
    dir: &Path,
    scenario: Option<&Path>,
    format: MapFormat,
    globals: &Globals,
) -> Result<(), ExitError> {
    let Some(cache_dir) = globals.cache.as_deref() else {
        return Err(ExitError::Input(
            "ccmt merge writes the joined map into the map cache, which --no-cache turns off; use --cache-dir DIR".into(),
        ));
    };
    let started = std::time::Instant::now();
    let input = |e: MergeError| ExitError::Input(e.to_string());
    let shards = merge::check_split(merge::read_dir(dir).map_err(input)?).map_err(input)?;
    let scenario: PathBuf = match scenario {
        Some(p) => p.to_path_buf(),
        None => shards[0].1.scenario.clone(),
    };
    let model = model::load(&scenario).map_err(|e| {
        ExitError::Input(format!(
            "the shards were built from {}, which cannot be loaded now (pass --scenario FILE): {e}",
            scenario.display()
        ))
    })?;
    let control = BuildControl {
        cancel: Some(&INTERRUPTED),
        ..BuildControl::default()
    };
    let identity = model.map_identity();
    let map = merge::merge(
        &model.map_request(),
        &identity,
        &scenario,
        &shards,
        &control,
    )
    .map_err(|e| match e {
        MergeError::Map(MapError::Cancelled) => ExitError::Interrupted,
        MergeError::Map(e) => ExitError::Failure(e.to_string()),
        e => ExitError::Input(e.to_string()),
    })?;
    let path = cache::save(cache_dir, &identity, &map).map_err(|e| {
        ExitError::Failure(format!(
            "cannot write the merged map into the cache {}: {e}",
            cache_dir.display()
        ))
    })?;
    if !globals.quiet {
        eprintln!(
            "merged {} shards of {} in {:.3} s; the map is cached in {}",
            shards.len(),
            dir.display(),
            started.elapsed().as_secs_f64(),
            path.display()
        );
    }
    let text = match format {
        MapFormat::Text => report::map::text(&model, &map, false),
        MapFormat::Json => pretty(&report::map::json(&model, &map, false)),
    };
    write_out(None, &mut |w| w.write_all(text.as_bytes()))
}
