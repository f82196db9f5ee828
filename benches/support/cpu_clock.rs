//! The benchmarks' CPU clocks: `clock_gettime` of the calling thread or of the whole process,
//! ns. Exact to the moment of the call, unlike `/proc/…/schedstat`, which lags a running
//! thread by up to a few milliseconds (docs/PERFORMANCE.md, "Where it stands"); unaffected by
//! other processes taking the cores away, unlike the wall clock. None where there is no such
//! clock.

/// On-CPU time of the calling thread, ns.
#[allow(dead_code)] // each benchmark uses one of the two
pub fn thread_ns() -> Option<u64> {
    #[cfg(unix)]
    return clock_ns(libc::CLOCK_THREAD_CPUTIME_ID);
    #[cfg(not(unix))]
    None
}

/// On-CPU time of every thread of this process (rayon's workers live as long as it, so a
/// difference of two readings is a run's CPU time), ns.
#[allow(dead_code)] // each benchmark uses one of the two
pub fn process_ns() -> Option<u64> {
    #[cfg(unix)]
    return clock_ns(libc::CLOCK_PROCESS_CPUTIME_ID);
    #[cfg(not(unix))]
    None
}

#[cfg(unix)]
fn clock_ns(clock: libc::clockid_t) -> Option<u64> {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec; the call writes nothing else.
    let rc = unsafe { libc::clock_gettime(clock, &mut t) };
    (rc == 0).then(|| t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64)
}
