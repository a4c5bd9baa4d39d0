//! This process's CPU time and peak memory, read from Linux's /proc (0 where unreadable).

/// CPU time of this process (all threads), in seconds, from /proc/self/stat (Linux; None
/// elsewhere). Clock ticks of 1/100 s (the kernel's USER_HZ).
pub fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces) in parentheses; utime and stime
    // are the 12th and 13th of them.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (u, s): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((u + s) / 100.0)
}

/// Peak resident memory of this process, in MiB (VmHWM), 0 where unreadable.
pub fn peak_mem_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// Resets the peak resident memory (Linux: `5` into /proc/self/clear_refs); false if refused.
pub fn reset_peak_mem() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}
