//! `ccmt bench map SCENARIO --after-edit KEY=VALUE`: the time from a parameter edit to a
//! current tree, as the explorer takes it (the map, cached with its footprints, then the BPA,
//! the weights, forward evolution and first passage), for a full rebuild and for the
//! incremental one (`map::incremental`) in the same run, alternating; the maps they give are
//! compared and a difference is an error.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;

use crate::exit::ExitError;
use crate::interrupt::INTERRUPTED;
use ccmt_engine::analysis::analyse;
use ccmt_engine::map::incremental::{Before, build_traced};
use ccmt_engine::map::{BuildControl, LoadedMap, Map, MapError, MapSource, load_or_build};
use ccmt_engine::model::Model;
use ccmt_engine::scenario::document;

/// The scenario's text with `KEY=VALUE` applied: a dotted key of a value the scenario has
/// (array elements by index: `system.brake_delivery.1`), the value in TOML (a bare word is
/// read as a string), through the scenario document (comments and layout kept).
pub fn edited_text(text: &str, edit: &str) -> Result<String, ExitError> {
    let usage = || {
        ExitError::Input(format!(
            "--after-edit takes KEY=VALUE with a dotted key of a value in the scenario, e.g. system.time_gap=1.5 (got `{edit}`)"
        ))
    };
    let (key, value) = edit.split_once('=').ok_or_else(usage)?;
    let (key, value) = (key.trim(), value.trim());
    if key.is_empty() || value.is_empty() {
        return Err(usage());
    }
    let value: toml_edit::Value = value
        .parse()
        .unwrap_or_else(|_| toml_edit::Value::from(value));
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e| ExitError::Input(format!("the scenario is not TOML: {e}")))?;
    let missing = |at: &str| {
        ExitError::Input(format!(
            "--after-edit: the scenario has no value at `{key}` (`{at}` not found); the edit replaces a value the scenario gives"
        ))
    };
    let path = document::key_path(&doc, key).map_err(|at| missing(&at))?;
    if !document::get(&doc, &path).is_some_and(toml_edit::Item::is_value) {
        return Err(missing(key));
    }
    document::set_value(&mut doc, &path, value).map_err(|_| missing(key))?;
    Ok(doc.to_string())
}

fn failure(e: MapError) -> ExitError {
    match e {
        MapError::Cancelled => ExitError::Interrupted,
        e => ExitError::Failure(e.to_string()),
    }
}

/// A fresh cache directory per timed run, so that each run builds and writes its entry.
struct ScratchCache(PathBuf);

impl ScratchCache {
    fn new(n: usize) -> Self {
        let dir = std::env::temp_dir().join(format!("ccmt-bench-edit-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Self(dir)
    }
}

impl Drop for ScratchCache {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The BPA and the rest of the explorer's analysis on `map`, in seconds.
fn analysis_seconds(model: &Model, map: &Map) -> Result<f64, ExitError> {
    let started = Instant::now();
    analyse(
        model,
        map,
        model.bpa_params(0),
        model.analysis.horizon,
        None,
        &|_| {},
    )
    .map_err(|e| ExitError::Failure(e.to_string()))?;
    Ok(started.elapsed().as_secs_f64())
}

pub fn run(scenario: &Path, edit: &str, repeats: usize) -> Result<serde_json::Value, ExitError> {
    let before = ccmt_engine::model::load(scenario)?;
    let text = ccmt_engine::scenario::read_text(scenario)?;
    let edited = edited_text(&text, edit)?;
    let base_dir = scenario.parent().unwrap_or(Path::new("."));
    let parsed = ccmt_engine::scenario::parse(&scenario.display().to_string(), &edited, base_dir)?;
    let after = Model::from_parsed(&parsed)?;
    let (id_before, id_after) = (before.map_identity(), after.map_identity());
    if id_before == id_after {
        return Err(ExitError::Input(format!(
            "--after-edit {edit} changes nothing the map depends on"
        )));
    }
    let control = BuildControl {
        cancel: Some(&INTERRUPTED),
        ..Default::default()
    };
    // The map on screen before the edit, with its footprints: built once, outside the timing.
    let started = Instant::now();
    let (base, _) =
        build_traced(&before.map_request(), &before.system, &control, None).map_err(failure)?;
    let base_seconds = started.elapsed().as_secs_f64();
    let plain_base = base.stats.seconds;
    let (mut full, mut incremental, mut incremental_map) = (Vec::new(), Vec::new(), Vec::new());
    let mut full_map = Vec::new();
    let mut counts = Default::default();
    let mut identical = true;
    for n in 0..repeats.max(1) {
        let cache = ScratchCache::new(2 * n);
        let started = Instant::now();
        let full_source = MapSource {
            cache: Some(&cache.0),
            before: None,
            footprints: false,
        };
        let rebuilt = load_or_build(
            &after.map_request(),
            &id_after,
            &after.system,
            &full_source,
            &control,
            &mut |_| {},
        )
        .map_err(failure)?
        .map;
        full_map.push(started.elapsed().as_secs_f64());
        analysis_seconds(&after, &rebuilt)?;
        full.push(started.elapsed().as_secs_f64());

        let cache = ScratchCache::new(2 * n + 1);
        let started = Instant::now();
        let incremental_source = MapSource {
            cache: Some(&cache.0),
            before: Some(Before {
                map: &base,
                identity: &id_before,
            }),
            footprints: true,
        };
        let LoadedMap { map, counts: c, .. } = load_or_build(
            &after.map_request(),
            &id_after,
            &after.system,
            &incremental_source,
            &control,
            &mut |_| {},
        )
        .map_err(failure)?;
        incremental_map.push(started.elapsed().as_secs_f64());
        analysis_seconds(&after, &map)?;
        incremental.push(started.elapsed().as_secs_f64());
        counts = c;
        identical &= map.same_as(&rebuilt);
    }
    if !identical {
        return Err(ExitError::Failure(format!(
            "the incremental map after {edit} differs from the full rebuild"
        )));
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (full_s, incremental_s) = (median(full), median(incremental));
    Ok(json!({
        "benchmark": "map after edit",
        "scenario": after.name,
        "edit": edit,
        "threads": rayon::current_num_threads(),
        "repeats": repeats.max(1),
        "cells_mapped": counts.simulated + counts.reused,
        "cells_resimulated": counts.simulated,
        "cells_reused": counts.reused,
        "full_to_current_tree_seconds_median": full_s,
        "full_map_seconds_median": median(full_map),
        "incremental_to_current_tree_seconds_median": incremental_s,
        "incremental_map_seconds_median": median(incremental_map),
        "speedup": full_s / incremental_s,
        "base_map_with_footprints_seconds": base_seconds,
        "base_map_build_seconds": plain_base,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_edit_replaces_the_value_and_keeps_the_comment() {
        let text = "[system]\ntime_gap = 1.3   # s\ndelivery = [1.0, 0.5]\n";
        let out = edited_text(text, "system.time_gap=1.8").unwrap();
        assert_eq!(
            out,
            "[system]\ntime_gap = 1.8   # s\ndelivery = [1.0, 0.5]\n"
        );
        let out = edited_text(text, "system.delivery.1=0.25").unwrap();
        assert!(out.contains("delivery = [1.0, 0.25]"), "{out}");
        for bad in [
            "system.time_gapx=1",
            "system.delivery.5=1",
            "time_gap",
            "=1",
        ] {
            assert!(edited_text(text, bad).is_err(), "{bad}");
        }
    }
}
