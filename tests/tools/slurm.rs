//! The map built across a real Slurm cluster: a private single-node cluster (munged, slurmctld
//! and slurmd from Debian's slurm-wlm and munge, started as root by tests/slurm/cluster.sh in a
//! temporary directory), the array job and the merge job that
//! `ccmt slurm scenarios/paper-baseline.toml --shards 4 --submit` writes and submits, and, after
//! both complete, the merged cache entry compared with a local build's byte for byte (but for the
//! wall-clock figures), as is the chain exported from each. The daemons are stopped whatever
//! happens, also when the test fails. The job scripts run by hand (no Slurm) give the same map and
//! carry the `#SBATCH` options given. Skipped with a message where Slurm or munge is missing or
//! the test does not run as root; required under CCMT_REQUIRE_TOOLS=1 (`.ci/run` installs the two
//! packages).

use std::path::{Path, PathBuf};
use std::process::Command;

const CLUSTER: &str = "tests/slurm/cluster.sh";
const SCENARIO: &str = "scenarios/paper-baseline.toml";
/// Bytes at the end of a cache file that depend on the clock: threads, seconds, step seconds
/// (8 bytes each), then the SHA-256 over the payload.
const CLOCK_TAIL: usize = 3 * 8 + 32;

fn missing_tool() -> Option<String> {
    for tool in [
        "munged",
        "slurmctld",
        "slurmd",
        "sbatch",
        "scontrol",
        "setsid",
    ] {
        let found = Command::new("sh")
            .args(["-c", &format!("command -v {tool}")])
            .output()
            .is_ok_and(|o| o.status.success());
        if !found {
            return Some(format!(
                "{tool} not found (apt-get install --no-install-recommends slurm-wlm munge)"
            ));
        }
    }
    let uid = Command::new("id").arg("-u").output().ok()?;
    if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
        return Some("the private Slurm cluster runs its daemons and jobs as root".into());
    }
    None
}

/// The cluster in a directory; stopped when dropped, also when the test panics.
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        // Stop whatever a failed start left, through the guard.
        let cluster = Cluster { dir: dir.into() };
        let out = Command::new("bash")
            .arg(CLUSTER)
            .arg("start")
            .arg(dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "the cluster did not start:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        cluster
    }

    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }

    /// Waits until a job (every task of an array) has finished; fails unless all completed.
    fn wait(&self, job: &str, timeout_s: u32) -> String {
        let out = Command::new("bash")
            .arg(CLUSTER)
            .arg("wait")
            .arg(&self.dir)
            .arg(job)
            .arg(timeout_s.to_string())
            .output()
            .unwrap();
        let said = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.status.success(), "job {job}: {said}");
        said
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(CLUSTER)
            .arg("stop")
            .arg(&self.dir)
            .output();
    }
}

fn ccmt(cache: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ccmt"));
    c.arg("--quiet").arg("--cache-dir").arg(cache);
    c
}

fn run_ok(c: &mut Command) -> String {
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "{c:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn only_map(dir: &Path) -> PathBuf {
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "map"))
        .collect();
    assert_eq!(
        files.len(),
        1,
        "one cached map in {}: {files:?}",
        dir.display()
    );
    files[0].clone()
}

/// The job ids in `submitted: map array job 12 (4 tasks), merge job 13 …`.
fn job_ids(said: &str) -> (String, String) {
    let after = |key: &str| -> String {
        let rest = &said[said
            .find(key)
            .unwrap_or_else(|| panic!("no `{key}` in: {said}"))
            + key.len()..];
        rest.chars().take_while(char::is_ascii_digit).collect()
    };
    (after("map array job "), after("merge job "))
}

#[test]
fn a_map_built_across_a_slurm_cluster_is_the_local_build() {
    if let Some(why) = missing_tool() {
        ccmt_testkit::tool_missing(&format!("Slurm: {why}"));
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let cluster = Cluster::start(&tmp.path().join("cluster"));
    let (shards, merged, local) = (
        tmp.path().join("shards"),
        tmp.path().join("merged"),
        tmp.path().join("local"),
    );
    let said = run_ok(
        ccmt(&merged)
            .env("SLURM_CONF", cluster.conf())
            .arg("slurm")
            .arg(SCENARIO)
            .args([
                "--shards",
                "4",
                "--cpus-per-task",
                "1",
                "--time",
                "10",
                "-o",
            ])
            .arg(&shards)
            .arg("--submit"),
    );
    let (map_job, merge_job) = job_ids(&said);
    let array = cluster.wait(&map_job, 600);
    assert_eq!(
        array.matches(" COMPLETED 0:0").count(),
        4,
        "four tasks: {array}"
    );
    cluster.wait(&merge_job, 300);
    for i in 0..4 {
        assert!(shards.join(format!("shard-{i}-of-4.ccmtshard")).is_file());
    }
    let merge_log = std::fs::read_dir(shards.join("logs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("merge-")
        })
        .expect("the merge job's log");
    assert!(
        std::fs::read_to_string(&merge_log)
            .unwrap()
            .contains("Cells mapped"),
        "the merge job printed the map's report"
    );

    run_ok(ccmt(&local).arg("map").arg(SCENARIO));
    let (a, b) = (only_map(&merged), only_map(&local));
    assert_eq!(a.file_name(), b.file_name(), "the same cache key");
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert_eq!(a.len(), b.len());
    assert!(
        a[..a.len() - CLOCK_TAIL] == b[..b.len() - CLOCK_TAIL],
        "the merged cache entry differs from the local build's before its clock figures"
    );
    let mut chains = Vec::new();
    for cache in [&merged, &local] {
        let out = tmp.path().join("chain.drn");
        run_ok(
            ccmt(cache)
                .arg("export")
                .arg(SCENARIO)
                .args(["--format", "drn", "--output"])
                .arg(&out),
        );
        chains.push(std::fs::read(&out).unwrap());
    }
    assert!(chains[0] == chains[1], "the exported chains differ");
    drop(cluster);
    // Stopped: no daemon of this cluster left (their pid files name them).
    for daemon in ["munged", "slurmctld", "slurmd"] {
        let pid =
            std::fs::read_to_string(tmp.path().join("cluster/run").join(format!("{daemon}.pid")))
                .unwrap_or_default();
        let pid = pid.trim();
        if !pid.is_empty() {
            let comm = std::fs::read_to_string(format!("/proc/{pid}/comm")).unwrap_or_default();
            assert_ne!(
                comm.trim(),
                daemon,
                "{daemon} ({pid}) still running after stop"
            );
        }
    }
}

/// The scripts themselves, without Slurm: each array task run by hand as the scheduler would
/// (`SLURM_ARRAY_TASK_ID` set, `#SBATCH` lines being comments), then the merge script, give the
/// local build's map; the directives carry the options given.
#[test]
fn the_job_scripts_build_the_map_when_run_by_hand() {
    let tmp = tempfile::tempdir().unwrap();
    let (shards, merged, local) = (
        tmp.path().join("shards"),
        tmp.path().join("merged"),
        tmp.path().join("local"),
    );
    let scenario = "scenarios/drift-analytic.toml";
    let said = run_ok(
        ccmt(&merged)
            .arg("slurm")
            .arg(scenario)
            .args(["--shards", "3", "--partition", "short", "--time", "5:00"])
            .args(["--cpus-per-task", "2", "--mem", "1G", "--max-running", "2"])
            .args(["--sbatch=--qos=debug", "-o"])
            .arg(&shards),
    );
    assert!(said.contains("submit with: sh "), "{said}");
    let map = std::fs::read_to_string(shards.join("map.sbatch")).unwrap();
    for line in [
        "#SBATCH --array=0-2%2",
        "#SBATCH --partition=short",
        "#SBATCH --time=5:00",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --mem=1G",
        "#SBATCH --qos=debug",
    ] {
        assert!(map.lines().any(|l| l == line), "no `{line}` in:\n{map}");
    }
    let merge = std::fs::read_to_string(shards.join("merge.sbatch")).unwrap();
    assert!(
        merge.lines().any(|l| l == "#SBATCH --partition=short"),
        "{merge}"
    );
    assert!(!merge.contains("--array"), "{merge}");
    for task in 0..3 {
        let out = Command::new("bash")
            .arg(shards.join("map.sbatch"))
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = Command::new("bash")
        .arg(shards.join("merge.sbatch"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    run_ok(ccmt(&local).arg("map").arg(scenario));
    let (a, b) = (only_map(&merged), only_map(&local));
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert!(a.len() == b.len() && a[..a.len() - CLOCK_TAIL] == b[..b.len() - CLOCK_TAIL]);
    // A second split into the same directory is refused: its shards would mix.
    let out = ccmt(&merged)
        .arg("slurm")
        .arg(scenario)
        .args(["--shards", "2", "-o"])
        .arg(&shards)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("already holds shard files"));
    // Values an #SBATCH line cannot hold, and a merge with nowhere to put the map.
    let other = tmp.path().join("other");
    for (args, says) in [
        (vec!["--time", "1 h"], "cannot hold blanks"),
        (vec!["--sbatch", "qos=debug"], "expected an sbatch option"),
        (vec!["--no-cache"], "--no-cache turns off"),
    ] {
        let out = ccmt(&merged)
            .args(["slurm", scenario, "--shards", "2", "-o"])
            .arg(&other)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
