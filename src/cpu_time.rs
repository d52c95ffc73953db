//! The calling thread's CPU clock, for per-stage CPU times in the report.
//!
//! Wall-clock spans of a stage overlap the other pipeline threads (the reader
//! reads ahead, the workers characterize other contours), so they add up to more
//! than the run took. A thread's CPU clock counts only what that thread ran:
//! the per-stage figures of a view add up to the CPU the view cost.
//!
//! On Unix this is `CLOCK_THREAD_CPUTIME_ID` (through `rustix`); elsewhere
//! the wall clock stands in.

/// A reading of the calling thread's CPU clock.
///
/// ```
/// let t = lacuna::cpu_time::ThreadTime::now();
/// let mut x = 0u64;
/// for i in 0..100_000u64 { x = x.wrapping_add(i * i); }
/// std::hint::black_box(x);
/// assert!(t.elapsed() >= 0.0);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ThreadTime {
    #[cfg(unix)]
    seconds: f64,
    #[cfg(not(unix))]
    start: std::time::Instant,
}

impl ThreadTime {
    /// The calling thread's CPU clock now.
    pub fn now() -> ThreadTime {
        #[cfg(unix)]
        {
            let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
            ThreadTime {
                seconds: t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9,
            }
        }
        #[cfg(not(unix))]
        {
            ThreadTime {
                start: std::time::Instant::now(),
            }
        }
    }

    /// CPU seconds the calling thread ran since `self` (read on the same thread).
    pub fn elapsed(&self) -> f64 {
        #[cfg(unix)]
        {
            (ThreadTime::now().seconds - self.seconds).max(0.0)
        }
        #[cfg(not(unix))]
        {
            self.start.elapsed().as_secs_f64()
        }
    }
}
