//! The flags every process of the stack shares: the domain, the silence
//! limits, the wake path and the CPUs.

use std::time::Duration;

use super::relay::Silence;
use super::wake::WakePath;
use super::{DEFAULT_DOMAIN, Domain, os};
use wire::cli::Failure;

/// `--domain` and the silence limits.
#[derive(Debug, Clone, clap::Args)]
pub struct BusArgs {
    /// The bus domain: processes see only their own domain's topics
    /// (letters, digits and '-').
    #[arg(long, default_value = DEFAULT_DOMAIN)]
    pub domain: String,
    /// Seconds to wait for the rest of the set at start-up.
    #[arg(long, default_value_t = 30.0, value_name = "S")]
    pub startup_timeout: f64,
    /// Seconds the input may stay silent once running.
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    pub silence_timeout: f64,
    /// How inlets sleep until notified (every process of a run should use
    /// the same; `scripts/bench-latency.sh --wake-paths` compares them).
    #[arg(long, value_enum, default_value_t = WakePath::default(), value_name = "NAME")]
    pub wake_path: WakePath,
    /// Run on these CPUs only (`0`, `1`, `0,1`, `0-1`); default: wherever
    /// the scheduler puts it.
    #[arg(long, value_name = "LIST")]
    pub cpu: Option<String>,
    /// Ask the kernel for a time slice of US µs (100 to 100000): a process
    /// with a shorter slice than the one that wakes it runs at once
    /// (EEVDF, Linux 6.12 on); default: the kernel's.
    #[arg(long, value_name = "US")]
    pub slice_us: Option<u64>,
}

impl BusArgs {
    /// The validated domain and its wake path; pins the process to
    /// `--cpu` and asks for its `--slice-us` first, so a bad flag stops it
    /// before it joins anything.
    pub fn domain(&self) -> Result<Domain, Failure> {
        if let Some(list) = &self.cpu {
            let cpus = cpu_list(list, &os::allowed_cpus()).map_err(Failure::Input)?;
            os::pin_to_cpus(&cpus).map_err(|e| Failure::input(format!("--cpu {list}: {e}")))?;
        }
        if let Some(us) = self.slice_us {
            apply_slice("--slice-us", us)?;
        }
        Ok(Domain::new(&self.domain).map_err(Failure::Input)?.with_wake_path(self.wake_path))
    }

    /// The validated silence limits.
    pub fn silence(&self) -> Result<Silence, Failure> {
        Ok(Silence {
            startup: seconds("--startup-timeout", self.startup_timeout)?,
            running: seconds("--silence-timeout", self.silence_timeout)?,
        })
    }
}

/// A positive, finite number of seconds given to `flag`.
pub fn seconds(flag: &str, s: f64) -> Result<Duration, Failure> {
    if !(s > 0.0) || !s.is_finite() {
        return Err(Failure::input(format!("{flag} {s}: must be a positive number of seconds")));
    }
    Ok(Duration::from_secs_f64(s))
}

/// Asks for a slice of `us` µs (given to `flag`), checked against
/// [`os::SLICE_US`]; a kernel that keeps its own slice is told on stderr
/// (the run goes on without).
pub fn apply_slice(flag: &str, us: u64) -> Result<(), Failure> {
    match os::request_slice(slice_in_range(flag, us)?) {
        Ok(got) if got == us => {}
        Ok(got) => {
            wire::say!("{flag} {us}: the kernel keeps a slice of {got} us (a custom slice needs Linux 6.12 or later)")
        }
        Err(e) => wire::say!("{flag} {us}: refused by the kernel ({e}); running with its slice"),
    }
    Ok(())
}

/// `us`, if it lies in [`os::SLICE_US`] (else the line naming `flag`).
pub fn slice_in_range(flag: &str, us: u64) -> Result<u64, Failure> {
    let (least, most) = os::SLICE_US;
    if !(least..=most).contains(&us) {
        return Err(Failure::input(format!(
            "{flag} {us}: must be {least} to {most} us (the kernel's range for a slice)"
        )));
    }
    Ok(us)
}

/// The CPUs of `--cpu LIST` (numbers and ranges `A-B`, comma-separated),
/// each one of `allowed`.
pub fn cpu_list(list: &str, allowed: &[usize]) -> Result<Vec<usize>, String> {
    let have = || match (allowed.first(), allowed.last()) {
        (Some(first), Some(last)) if last - first + 1 == allowed.len() => format!("{first}-{last}"),
        _ => format!("{allowed:?}"),
    };
    let bad = |why: String| format!("--cpu {list}: {why}");
    let mut cpus = Vec::new();
    for part in list.split(',') {
        let (from, to) = part.split_once('-').unwrap_or((part, part));
        let number =
            |s: &str| s.trim().parse::<usize>().map_err(|_| bad(format!("{part:?} is not a CPU number or range")));
        let (from, to) = (number(from)?, number(to)?);
        if from > to {
            return Err(bad(format!("range {part} runs backwards")));
        }
        for cpu in from..=to {
            if !allowed.contains(&cpu) {
                return Err(bad(format!("CPU {cpu} does not exist here (this process may use CPUs {})", have())));
            }
            if !cpus.contains(&cpu) {
                cpus.push(cpu);
            }
        }
    }
    Ok(cpus)
}

#[cfg(test)]
mod tests {
    use super::cpu_list;

    #[test]
    fn cpu_lists_take_numbers_and_ranges_of_existing_cpus() {
        let two = [0, 1];
        assert_eq!(cpu_list("0", &two), Ok(vec![0]));
        assert_eq!(cpu_list("1,0", &two), Ok(vec![1, 0]));
        assert_eq!(cpu_list("0-1", &two), Ok(vec![0, 1]));
        assert_eq!(cpu_list("0,0-1", &two), Ok(vec![0, 1]));
        let missing = cpu_list("0,2", &two).expect_err("CPU 2");
        assert_eq!(missing, "--cpu 0,2: CPU 2 does not exist here (this process may use CPUs 0-1)");
        for bad in ["", "x", "1-0", "0,", "-1", "0-"] {
            assert!(cpu_list(bad, &two).expect_err(bad).starts_with(&format!("--cpu {bad}: ")), "{bad}");
        }
    }
}
