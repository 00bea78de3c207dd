//! Lock-step's default placement: the plant and the controller pinned to two CPUs of distinct
//! cores (each step is two hand-offs, and a process that migrates or shares a core with its
//! partner pays for it on every one).

/// Two CPUs of `cpus` on distinct cores, the highest-numbered first (CPU 0 takes most of the
/// host's interrupts); none with fewer than two.
pub fn distinct_cores(cpus: &[usize]) -> Option<[usize; 2]> {
    pick(cpus, core_of)
}

/// A CPU's core as the kernel names it: (package, core), or the CPU itself where unknown.
fn core_of(cpu: usize) -> (i64, i64) {
    let read = |leaf: &str| {
        std::fs::read_to_string(format!("/sys/devices/system/cpu/cpu{cpu}/topology/{leaf}"))
            .ok()
            .and_then(|s| s.trim().parse::<i64>().ok())
    };
    match (read("physical_package_id"), read("core_id")) {
        (Some(p), Some(c)) => (p, c),
        _ => (-1, cpu as i64),
    }
}

fn pick(cpus: &[usize], core: impl Fn(usize) -> (i64, i64)) -> Option<[usize; 2]> {
    let mut from_top: Vec<usize> = cpus.to_vec();
    from_top.sort_unstable_by(|a, b| b.cmp(a));
    let (&first, rest) = from_top.split_first()?;
    let other = rest.iter().copied().find(|&c| core(c) != core(first)).or_else(|| rest.first().copied())?;
    Some([first, other])
}

#[cfg(test)]
mod tests {
    use super::pick;

    #[test]
    fn two_cpus_of_distinct_cores_where_there_are_siblings() {
        // Four CPUs, two cores of two hyperthreads each: 0 and 2 on core 0, 1 and 3 on core 1.
        let core = |c: usize| (0, (c % 2) as i64);
        assert_eq!(pick(&[0, 1, 2, 3], core), Some([3, 2]));
        assert_eq!(pick(&[0, 1], |c| (0, c as i64)), Some([1, 0]));
        // Only siblings allowed: two CPUs still, of one core.
        assert_eq!(pick(&[1, 3], core), Some([3, 1]));
        assert_eq!(pick(&[5], core), None);
        assert_eq!(pick(&[], core), None);
    }
}
