//! `ccmt slurm SCENARIO --shards N`: the job scripts of a map built across a Slurm cluster. An
//! array job whose task `I` runs `ccmt map SCENARIO --shard I/N -o DIR`, a merge job that runs
//! `ccmt merge DIR` once every task has succeeded, and a script submitting both. All nodes must
//! see the same file system at the same paths: the ccmt executable, the scenario, DIR and the
//! map cache are named by absolute path.

use std::path::{Path, PathBuf};

use ccmt_engine::map::Extent;
use ccmt_engine::map::shard::split_cells;
use ccmt_engine::map::shard_file::EXTENSION;

use super::{Globals, SlurmArgs};
use crate::exit::ExitError;

/// Quotes a word for sh.
fn quote(word: &str) -> String {
    if !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+:,=@%".contains(c))
    {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

fn quote_path(path: &Path) -> String {
    quote(&path.to_string_lossy())
}

/// A value for an `#SBATCH` line, which sbatch reads without shell quoting.
fn directive_value(option: &str, value: &str) -> Result<String, ExitError> {
    if value.is_empty() || value.chars().any(|c| c.is_whitespace() || c == '#') {
        return Err(ExitError::Input(format!(
            "{option} `{value}`: an sbatch directive cannot hold blanks or `#`; give a value without them"
        )));
    }
    Ok(value.to_string())
}

/// An absolute path for the scripts, checked to fit an `#SBATCH` line.
fn absolute(path: &Path, what: &str) -> Result<PathBuf, ExitError> {
    let p = std::fs::canonicalize(path)
        .map_err(|e| ExitError::Input(format!("{what} {}: {e}", path.display())))?;
    if p.to_string_lossy()
        .chars()
        .any(|c| c.is_whitespace() || c == '#')
    {
        return Err(ExitError::Input(format!(
            "{what} {}: sbatch directives cannot name a path with blanks or `#`; use another",
            p.display()
        )));
    }
    Ok(p)
}

struct Scripts {
    map: String,
    merge: String,
    submit: String,
}

fn scripts(
    args: &SlurmArgs,
    ccmt: &Path,
    scenario: &Path,
    dir: &Path,
    cache: &Path,
    stem: &str,
) -> Result<Scripts, ExitError> {
    let mut common: Vec<String> = Vec::new();
    if let Some(p) = &args.partition {
        common.push(format!(
            "--partition={}",
            directive_value("--partition", p)?
        ));
    }
    if let Some(a) = &args.account {
        common.push(format!("--account={}", directive_value("--account", a)?));
    }
    for extra in &args.sbatch {
        if !extra.starts_with('-') {
            return Err(ExitError::Input(format!(
                "--sbatch `{extra}`: expected an sbatch option such as --qos=debug"
            )));
        }
        common.push(directive_value("--sbatch", extra)?);
    }
    let n = args.shards;
    let mut map_opts = vec![
        format!("--job-name=ccmt-map-{stem}"),
        match args.max_running {
            Some(m) => format!("--array=0-{}%{m}", n - 1),
            None => format!("--array=0-{}", n - 1),
        },
        format!("--output={}/logs/map-%A_%a.log", dir.display()),
    ];
    if let Some(t) = &args.time {
        map_opts.push(format!("--time={}", directive_value("--time", t)?));
    }
    if let Some(c) = args.cpus_per_task {
        map_opts.push(format!("--cpus-per-task={c}"));
    }
    if let Some(m) = &args.mem {
        map_opts.push(format!("--mem={}", directive_value("--mem", m)?));
    }
    map_opts.extend(common.iter().cloned());
    let mut merge_opts = vec![
        format!("--job-name=ccmt-merge-{stem}"),
        format!("--output={}/logs/merge-%j.log", dir.display()),
    ];
    if let Some(t) = args.merge_time.as_ref().or(args.time.as_ref()) {
        merge_opts.push(format!("--time={}", directive_value("--time", t)?));
    }
    if let Some(m) = args.merge_mem.as_ref().or(args.mem.as_ref()) {
        merge_opts.push(format!("--mem={}", directive_value("--mem", m)?));
    }
    merge_opts.extend(common);
    let directives =
        |opts: &[String]| -> String { opts.iter().map(|o| format!("#SBATCH {o}\n")).collect() };
    let (q_ccmt, q_scenario, q_dir) = (quote_path(ccmt), quote_path(scenario), quote_path(dir));
    let q_cache = quote_path(cache);
    let map = format!(
        "#!/bin/bash\n\
         # Written by `ccmt slurm`: task I of this array maps shard I/{n} of {scenario}.\n\
         # Submit with {dir}/submit.sh. Rerun failed tasks with\n\
         #   sbatch --array=I,J {dir}/map.sbatch\n\
         # then merge with: sbatch {dir}/merge.sbatch\n\
         {}set -euo pipefail\n\
         exec {q_ccmt} --quiet --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" \\\n    \
         map {q_scenario} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" -o {q_dir}\n",
        directives(&map_opts),
        scenario = scenario.display(),
        dir = dir.display(),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # Written by `ccmt slurm`: joins the {n} shards in {dir} into the map of {scenario}\n\
         # and caches it in {cache}, where `ccmt run`, `forward` and `export` find it.\n\
         {}set -euo pipefail\n\
         exec {q_ccmt} --quiet --cache-dir {q_cache} merge {q_dir}\n",
        directives(&merge_opts),
        scenario = scenario.display(),
        dir = dir.display(),
        cache = cache.display(),
    );
    let submit = format!(
        "#!/bin/sh\n\
         # Written by `ccmt slurm`: submits the map array job and the merge job after it.\n\
         set -eu\n\
         map=$(sbatch --parsable {q_dir}/map.sbatch)\n\
         map=${{map%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$map\" --kill-on-invalid-dep=yes {q_dir}/merge.sbatch)\n\
         merge=${{merge%%;*}}\n\
         echo \"submitted: map array job $map ({n} tasks), merge job $merge (runs once every task has succeeded)\"\n\
         echo \"logs: {dir}/logs/\"\n",
        dir = dir.display(),
    );
    Ok(Scripts { map, merge, submit })
}

/// `ccmt slurm`.
pub fn execute(args: SlurmArgs, globals: &Globals) -> Result<(), ExitError> {
    // The scenario is checked here, not first on the cluster.
    let model = ccmt_engine::model::load(&args.scenario)?;
    let cells = split_cells(&model.map_request()).count();
    let Some(cache) = globals.cache.as_deref() else {
        return Err(ExitError::Input(
            "the merge job writes the map into the map cache, which --no-cache turns off; use --cache-dir DIR".into(),
        ));
    };
    let stem = args
        .scenario
        .file_stem()
        .map_or("scenario".to_string(), |s| s.to_string_lossy().to_string());
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.shards")));
    let failure = |what: &Path, e: std::io::Error| {
        ExitError::Failure(format!("cannot write {}: {e}", what.display()))
    };
    std::fs::create_dir_all(dir.join("logs")).map_err(|e| failure(&dir, e))?;
    std::fs::create_dir_all(cache).map_err(|e| failure(cache, e))?;
    let dir = absolute(&dir, "-o")?;
    let cache = absolute(cache, "the map cache")?;
    let scenario = absolute(&args.scenario, "the scenario")?;
    let ccmt = std::env::current_exe()
        .and_then(std::fs::canonicalize)
        .map_err(|e| ExitError::Failure(format!("cannot find the ccmt executable: {e}")))?;
    let ccmt = absolute(&ccmt, "the ccmt executable")?;
    let stale = std::fs::read_dir(&dir)
        .map_err(|e| failure(&dir, e))?
        .filter_map(Result::ok)
        .any(|e| e.path().extension().is_some_and(|x| x == EXTENSION));
    if stale {
        return Err(ExitError::Input(format!(
            "{} already holds shard files (*.{EXTENSION}) of an earlier split; remove them or choose another -o",
            dir.display()
        )));
    }
    let stem: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let s = scripts(&args, &ccmt, &scenario, &dir, &cache, &stem)?;
    for (name, text) in [
        ("map.sbatch", &s.map),
        ("merge.sbatch", &s.merge),
        ("submit.sh", &s.submit),
    ] {
        let path = dir.join(name);
        ccmt_engine::fsutil::write_atomic(&path, text.as_bytes()).map_err(|e| failure(&path, e))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))
                .map_err(|e| failure(&path, e))?;
        }
    }
    let submit = dir.join("submit.sh");
    println!(
        "wrote {0}/map.sbatch (an array of {1} shard tasks), {0}/merge.sbatch and {0}/submit.sh",
        dir.display(),
        args.shards
    );
    println!(
        "the shards map the {cells} cells outside the Top Events, {} or {} each{}",
        cells / args.shards as usize,
        cells.div_ceil(args.shards as usize),
        if model.extent == Extent::Reachable {
            "; the merge keeps the reachable ones (`ccmt map` prints how many a single build maps)"
        } else {
            ""
        }
    );
    if args.submit {
        let out = std::process::Command::new("sh")
            .arg(&submit)
            .output()
            .map_err(|e| ExitError::Failure(format!("cannot run {}: {e}", submit.display())))?;
        if !out.status.success() {
            return Err(ExitError::Failure(format!(
                "submitting failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        print!("{}", String::from_utf8_lossy(&out.stdout));
    } else {
        println!("submit with: sh {}", quote_path(&submit));
    }
    println!(
        "once the merge job has finished, ccmt run {} --cache-dir {} reads the map from the cache",
        quote_path(&scenario),
        quote_path(&cache)
    );
    Ok(())
}
