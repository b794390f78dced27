//! How much memory this process may use: the least of the machine's physical memory, the
//! process's resource limits (`ulimit -v`, `ulimit -d`) and its control group's limit
//! (`memory.max` of cgroup v2, `memory.limit_in_bytes` of v1). A size check compares its
//! estimate with this, and names the limit that binds.

/// A limit on the memory of this process, and where it comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemoryLimit {
    pub bytes: u64,
    /// In words, for a message: "this machine has", "the address-space limit (ulimit -v) is".
    pub source: &'static str,
}

impl MemoryLimit {
    /// "this machine has 15.5 GiB".
    pub fn describe(&self) -> String {
        format!("{} {}", self.source, human_bytes(self.bytes))
    }
}

/// The binding limit on this process's memory, when any can be read.
pub fn memory_limit() -> Option<MemoryLimit> {
    let mut limits = Vec::new();
    if let Some(bytes) = physical_memory() {
        limits.push(MemoryLimit {
            bytes,
            source: "this machine has",
        });
    }
    #[cfg(unix)]
    {
        if let Some(bytes) = rlimit(libc::RLIMIT_AS) {
            limits.push(MemoryLimit {
                bytes,
                source: "the address-space limit (ulimit -v) is",
            });
        }
        if let Some(bytes) = rlimit(libc::RLIMIT_DATA) {
            limits.push(MemoryLimit {
                bytes,
                source: "the data-segment limit (ulimit -d) is",
            });
        }
    }
    if let Some(bytes) = cgroup_limit() {
        limits.push(MemoryLimit {
            bytes,
            source: "the control group's memory limit is",
        });
    }
    limits.into_iter().min_by_key(|l| l.bytes)
}

/// Physical memory of this machine, when it can be read.
pub fn physical_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
type Resource = libc::__rlimit_resource_t;
#[cfg(all(unix, not(all(target_os = "linux", target_env = "gnu"))))]
type Resource = libc::c_int;

#[cfg(unix)]
fn rlimit(resource: Resource) -> Option<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes into the struct it is given and reads nothing else.
    let status = unsafe { libc::getrlimit(resource, &mut limit) };
    #[allow(clippy::unnecessary_cast)] // rlim_t is u64 on Linux, not on every Unix
    let current = limit.rlim_cur as u64;
    (status == 0 && limit.rlim_cur != libc::RLIM_INFINITY).then_some(current)
}

/// The memory limit of this process's control group (v2, else v1), when it has one.
fn cgroup_limit() -> Option<u64> {
    let groups = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let mut least: Option<u64> = None;
    for line in groups.lines() {
        // "0::/user.slice/…" (v2) or "4:memory:/…" (v1).
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let path = path.trim_start_matches('/');
        let candidates: Vec<std::path::PathBuf> = if controllers.is_empty() {
            ancestors("/sys/fs/cgroup", path, "memory.max")
        } else if controllers.split(',').any(|c| c == "memory") {
            ancestors("/sys/fs/cgroup/memory", path, "memory.limit_in_bytes")
        } else {
            continue;
        };
        for file in candidates {
            let Ok(text) = std::fs::read_to_string(&file) else {
                continue;
            };
            // "max" (v2) or a huge number (v1) means no limit.
            if let Ok(bytes) = text.trim().parse::<u64>()
                && bytes < (1 << 60)
            {
                least = Some(least.map_or(bytes, |l| l.min(bytes)));
            }
        }
    }
    least
}

/// `root/path/file` and the same file in every group above it: a parent's limit binds too.
fn ancestors(root: &str, path: &str, file: &str) -> Vec<std::path::PathBuf> {
    let mut dir = std::path::PathBuf::from(root).join(path);
    let mut out = Vec::new();
    loop {
        out.push(dir.join(file));
        if dir.as_os_str().len() <= root.len() || !dir.pop() {
            break;
        }
    }
    out
}

/// Bytes in binary units: "1.5 GiB".
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} B")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_binding_limit_is_at_most_physical_memory() {
        let physical = physical_memory().expect("/proc/meminfo");
        let limit = memory_limit().unwrap();
        assert!(limit.bytes <= physical, "{limit:?}");
    }

    #[test]
    fn every_group_above_is_consulted() {
        let files = ancestors("/sys/fs/cgroup", "a/b", "memory.max");
        assert_eq!(
            files,
            [
                "/sys/fs/cgroup/a/b/memory.max",
                "/sys/fs/cgroup/a/memory.max",
                "/sys/fs/cgroup/memory.max"
            ]
            .map(std::path::PathBuf::from)
        );
    }
}
