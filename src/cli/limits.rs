//! Counts from the command line checked against what they would need before anything is
//! allocated or started: memory against the least of physical memory, rlimits and the
//! cgroup's limit (`ccmt_engine::resources`), and, for counts of work, the time at a rate
//! measured on this run. A count that cannot be met is refused with exit status 2 and the
//! estimate, never left to end in "memory allocation failed", a panic on overflow, or a run
//! that would outlast any user.

use ccmt_engine::resources::{human_bytes, memory_limit};

use crate::exit::ExitError;

/// The most worker threads: far more than any machine's cores, well below where the kernel's
/// thread limits and the stacks' address space would fail.
pub const MAX_THREADS: usize = 1024;

/// Address space a worker thread reserves (its stack and the allocator's arena, roughly).
const BYTES_PER_THREAD: u64 = 8 << 20;

/// Work estimated to take longer than this is refused: a count that large is a slip of the
/// keyboard, and a run of weeks should be split (or given on purpose with smaller counts).
pub const MAX_SECONDS: f64 = 7.0 * 24.0 * 3600.0;

/// Refuses `bytes` of memory when this process may not have them.
pub fn check_memory(what: &str, bytes: u64) -> Result<(), ExitError> {
    match memory_limit() {
        Some(limit) if bytes > limit.bytes => Err(ExitError::Input(format!(
            "{what} needs about {} of memory; {}",
            human_bytes(bytes),
            limit.describe()
        ))),
        _ => Ok(()),
    }
}

/// Refuses work estimated at more than `MAX_SECONDS`.
pub fn check_time(what: &str, seconds: f64) -> Result<(), ExitError> {
    if seconds > MAX_SECONDS || seconds.is_nan() {
        return Err(ExitError::Input(format!(
            "{what} would take about {} on this machine; at most {} of work is started at once",
            human_seconds(seconds),
            human_seconds(MAX_SECONDS)
        )));
    }
    Ok(())
}

/// `--threads N`: at least one, at most `MAX_THREADS`, and their stacks within memory.
pub fn check_threads(n: usize) -> Result<(), ExitError> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if n == 0 || n > MAX_THREADS {
        return Err(ExitError::Input(format!(
            "--threads {n}: give 1 to {MAX_THREADS} worker threads (this machine has {cores} cores)"
        )));
    }
    check_memory(
        &format!("--threads {n}"),
        (n as u64).saturating_mul(BYTES_PER_THREAD),
    )
}

/// `a × b × …` of counts, or a refusal naming `what` when it does not fit in 64 bits.
pub fn product(what: &str, factors: &[u64]) -> Result<u64, ExitError> {
    factors
        .iter()
        .try_fold(1u64, |acc, &f| acc.checked_mul(f))
        .ok_or_else(|| {
            ExitError::Input(format!(
                "{what}: {} is too large to count; give a smaller count",
                factors
                    .iter()
                    .map(u64::to_string)
                    .collect::<Vec<_>>()
                    .join(" × ")
            ))
        })
}

/// "3.2 h", "41 years".
pub fn human_seconds(seconds: f64) -> String {
    const UNITS: [(f64, &str); 5] = [
        (365.25 * 86_400.0, "years"),
        (86_400.0, "days"),
        (3_600.0, "h"),
        (60.0, "min"),
        (1.0, "s"),
    ];
    if !seconds.is_finite() {
        return "forever".into();
    }
    for (size, unit) in UNITS {
        if seconds >= size {
            return format!("{:.1} {unit}", seconds / size);
        }
    }
    format!("{seconds:.2} s")
}

/// Seconds one step of the system takes on one thread, measured for about 20 ms from the
/// centre of the first initial cell (each step from the same point, so that the trajectory
/// stays where the scenario starts).
pub fn seconds_per_step(model: &ccmt_engine::model::Model) -> f64 {
    let Some(&(cell, _)) = model.initial.first() else {
        return 0.0;
    };
    let space = &model.space;
    let mut partitions = vec![0; space.variables.len()];
    let mut modes = vec![0; space.modes.len()];
    space.decode_region(cell.region, &mut partitions, &mut modes);
    let centre = space.centre(&partitions);
    let components = space.config_states(cell.config);
    let started = std::time::Instant::now();
    let mut steps = 0u32;
    while steps < 100_000 && started.elapsed() < std::time::Duration::from_millis(20) {
        let mut state = centre.clone();
        let mut m = modes.clone();
        model.system.step(model.dt, &mut state, &mut m, &components);
        std::hint::black_box(&state);
        steps += 1;
    }
    started.elapsed().as_secs_f64() / f64::from(steps.max(1))
}

/// Refuses `trajectories × steps` system steps that would take longer than `MAX_SECONDS` on
/// the pool's threads.
pub fn check_steps_of_work(
    what: &str,
    model: &ccmt_engine::model::Model,
    factors: &[u64],
) -> Result<(), ExitError> {
    let steps = product(what, factors)?;
    let threads = rayon::current_num_threads().max(1) as f64;
    check_time(what, steps as f64 * seconds_per_step(model) / threads)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_product_that_overflows_is_refused_and_one_that_fits_is_exact() {
        assert_eq!(product("x", &[3, 5, 7]).unwrap(), 105);
        assert!(product("x", &[u64::MAX, 2]).is_err());
    }

    #[test]
    fn time_is_put_in_the_largest_unit_it_fills() {
        assert_eq!(human_seconds(90.0), "1.5 min");
        assert_eq!(human_seconds(2.0 * 86_400.0), "2.0 days");
    }
}
