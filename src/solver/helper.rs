//! A second thread a solver keeps for the other half of its passes over
//! long curves ([`Helper::join`]): the assembly, the predictor's chord
//! turns, the continuity check and the residual.
//!
//! A thread spawned for every assembly costs its start: measured on these
//! 2-core virtual machines, a scoped spawn and join around 60 us of work
//! took 80-135 us (median), and waking a sleeping thread pool (rayon's,
//! whose workers sleep after a few microseconds idle) from a solve's pace
//! (one assembly every millisecond or two) about as much. On a
//! 10,000-vertex curve that is a third of an assembly. So the helper,
//! started at a solver's first long assembly, stays awake between jobs for
//! [`AWAKE`] (yielding its core to any other thread that wants it), then
//! sleeps until the next job wakes it. A solver's clones share it (the
//! editor solves on a clone every step); the last one dropped ends it. On a
//! machine with one core there is none: both halves run on the caller.

use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

/// How long the helper waits awake for the next job after one: longer than
/// the gaps between a drag step's passes on curves long enough to use it
/// (under 1 ms at 10,000 vertices, a few at 100,000), short enough that an
/// idle editor costs next to nothing (a reviewer measured 30 ms of CPU after
/// one job with 30 ms here).
const AWAKE: Duration = Duration::from_millis(10);

const IDLE: u8 = 0;
const POSTED: u8 = 1;
const DONE: u8 = 2;
const EXIT: u8 = 3;

/// A job posted to the helper: a closure on the poster's stack, its
/// lifetime erased. [`Helper::join`] does not return (nor unwind) before
/// the helper has marked it done, so it never outlives what it borrows.
struct Job(*mut (dyn FnMut() + Send + 'static));

// SAFETY: the closure behind the pointer is `Send`; the pointer is only
// dereferenced by the helper while the poster waits for it.
unsafe impl Send for Job {}

struct Shared {
    state: AtomicU8,
    job: Mutex<Option<Job>>,
    asleep: AtomicBool,
}

/// The helper thread of one solver and its clones; none until the first
/// [`Helper::join`].
#[derive(Clone, Default)]
pub(crate) struct Helper {
    inner: Arc<Inner>,
}

#[derive(Default)]
struct Inner {
    /// The thread and what it shares; `None` inside if it could not be
    /// started (or there is one core).
    running: OnceLock<Option<(Arc<Shared>, JoinHandle<()>)>>,
    /// Whether a join is under way (a second one at the same time, from
    /// another thread sharing the solver, runs its halves itself).
    busy: AtomicBool,
}

impl std::fmt::Debug for Helper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if matches!(self.inner.running.get(), Some(Some(_))) { "Helper(running)" } else { "Helper(none)" })
    }
}

/// Waits, when dropped (returned from or unwound through), until the helper
/// has marked the posted job done, then frees the helper for the next join:
/// the job borrows the poster's stack.
struct Posted<'a> {
    shared: &'a Shared,
    busy: &'a AtomicBool,
}

impl Drop for Posted<'_> {
    fn drop(&mut self) {
        let mut spins = 0u32;
        while self.shared.state.load(Ordering::Acquire) != DONE {
            if spins < 4096 {
                spins += 1;
                std::hint::spin_loop();
            } else {
                thread::yield_now();
            }
        }
        self.shared.state.store(IDLE, Ordering::Relaxed);
        self.busy.store(false, Ordering::Release);
    }
}

impl Helper {
    /// Runs `a` here and `b` on the helper thread at the same time, and
    /// returns both results; a panic in either is resumed here once both
    /// have ended. Where no thread can be started, both run here, `a` first.
    pub(crate) fn join<RA, RB: Send>(&self, a: impl FnOnce() -> RA, b: impl FnOnce() -> RB + Send) -> (RA, RB) {
        let Some((shared, handle)) = self.started() else {
            return (a(), b());
        };
        let busy = &self.inner.busy;
        if busy.swap(true, Ordering::Acquire) {
            return (a(), b());
        }
        let mut b = Some(b);
        let mut out: Option<thread::Result<RB>> = None;
        let mut job = || {
            if let Some(b) = b.take() {
                out = Some(catch_unwind(AssertUnwindSafe(b)));
            }
        };
        let here = {
            let ptr: *mut (dyn FnMut() + Send + '_) = &mut job;
            // SAFETY: only the lifetime changes; `posted`, dropped before
            // `job` whether `a` returns or unwinds, waits until the helper
            // is done with it (see `Job`).
            let ptr: *mut (dyn FnMut() + Send + 'static) = unsafe { std::mem::transmute(ptr) };
            *shared.job.lock().unwrap_or_else(|e| e.into_inner()) = Some(Job(ptr));
            let posted = Posted { shared, busy };
            shared.state.store(POSTED, Ordering::SeqCst);
            if shared.asleep.load(Ordering::SeqCst) {
                handle.thread().unpark();
            }
            let here = catch_unwind(AssertUnwindSafe(a));
            drop(posted);
            here
        };
        drop(job);
        let there = out.unwrap_or_else(|| Err(Box::new("the helper thread did not run its job")));
        match (here, there) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(p), _) | (_, Err(p)) => resume_unwind(p),
        }
    }

    /// The running helper, started if there is none yet (`None` if the
    /// system refuses a thread).
    fn started(&self) -> Option<&(Arc<Shared>, JoinHandle<()>)> {
        self.inner
            .running
            .get_or_init(|| {
                // (on one core the caller would spin while the helper waits for it)
                if thread::available_parallelism().map_or(1, |n| n.get()) < 2 {
                    return None;
                }
                let shared = Arc::new(Shared { state: AtomicU8::new(IDLE), job: Mutex::new(None), asleep: AtomicBool::new(false) });
                let theirs = Arc::clone(&shared);
                let handle = thread::Builder::new().name("flexcurve-solve".into()).spawn(move || serve(&theirs)).ok()?;
                Some((shared, handle))
            })
            .as_ref()
    }

    /// `f` over `0..len` in two halves, `0..mid` here and `mid..len` on the
    /// helper (`mid` a multiple of four, see [`middle`]), where `len` is at
    /// least `parallel_from`; else over the whole here (and the second
    /// result is `None`).
    pub(crate) fn halves<R: Send>(&self, len: usize, parallel_from: usize, f: impl Fn(std::ops::Range<usize>) -> R + Sync) -> (R, Option<R>) {
        match middle(len, parallel_from) {
            Some(mid) => {
                let (a, b) = self.join(|| f(0..mid), || f(mid..len));
                (a, Some(b))
            }
            None => (f(0..len), None),
        }
    }

    /// [`Helper::halves`] writing into `data`: `f` gets each half and the
    /// index in `data` it starts at.
    pub(crate) fn halves_mut<T: Send, R: Send>(&self, data: &mut [T], parallel_from: usize, f: impl Fn(&mut [T], usize) -> R + Sync) -> (R, Option<R>) {
        match middle(data.len(), parallel_from) {
            Some(mid) => {
                let (first, second) = data.split_at_mut(mid);
                let (a, b) = self.join(|| f(first, 0), || f(second, mid));
                (a, Some(b))
            }
            None => (f(data, 0), None),
        }
    }
}

/// Where [`Helper::halves`] splits `0..len`: half way, down to a multiple
/// of four (the passes' lanes of four stay as on one thread), where `len`
/// is at least `parallel_from`.
fn middle(len: usize, parallel_from: usize) -> Option<usize> {
    (len >= parallel_from.max(8)).then_some(len / 8 * 4)
}

impl Drop for Inner {
    fn drop(&mut self) {
        if let Some(Some((shared, handle))) = self.running.take() {
            shared.state.store(EXIT, Ordering::SeqCst);
            handle.thread().unpark();
            let _ = handle.join();
        }
    }
}

/// The helper thread: runs posted jobs, awake for [`AWAKE`] after each.
fn serve(shared: &Shared) {
    let mut since = Instant::now();
    loop {
        match shared.state.load(Ordering::Acquire) {
            POSTED => {
                let job = shared.job.lock().unwrap_or_else(|e| e.into_inner()).take();
                if let Some(Job(ptr)) = job {
                    // SAFETY: see `Job`; the closure catches its own panics.
                    unsafe { (*ptr)() };
                }
                shared.state.store(DONE, Ordering::Release);
                since = Instant::now();
            }
            EXIT => return,
            _ if since.elapsed() < AWAKE => thread::yield_now(),
            _ => {
                // (the poster stores POSTED then reads `asleep`; this stores
                // `asleep` then reads the state: one of the two sees the other)
                shared.asleep.store(true, Ordering::SeqCst);
                if shared.state.load(Ordering::SeqCst) == IDLE {
                    thread::park();
                }
                shared.asleep.store(false, Ordering::SeqCst);
                since = Instant::now();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Helper;

    #[test]
    fn both_halves_run_and_return_their_results() {
        let helper = Helper::default();
        let mut data: Vec<u64> = (0..10_000).collect();
        for round in 0..50u64 {
            let (a, b) = data.split_at_mut(5_000);
            let (sa, sb) = helper.join(
                || a.iter_mut().map(|x| std::mem::replace(x, *x + round)).sum::<u64>(),
                || b.iter_mut().map(|x| std::mem::replace(x, *x + round)).sum::<u64>(),
            );
            let base: u64 = (0..10_000u64).sum::<u64>() + 10_000 * (0..round).sum::<u64>();
            assert_eq!(sa + sb, base, "round {round}");
        }
        assert!(data.iter().enumerate().all(|(i, &x)| x == i as u64 + (0..50).sum::<u64>()));
    }

    #[test]
    fn a_panic_on_the_helper_reaches_the_caller_and_the_helper_still_serves() {
        let helper = Helper::default();
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| helper.join(|| 1, || -> i32 { panic!("boom") })));
        assert!(caught.is_err());
        assert_eq!(helper.join(|| 2, || 3), (2, 3));
    }

    #[test]
    fn the_helper_wakes_from_sleep_for_a_later_job() {
        let helper = Helper::default();
        assert_eq!(helper.join(|| 1, || 2), (1, 2));
        std::thread::sleep(super::AWAKE * 3);
        assert_eq!(helper.join(|| 3, || 4), (3, 4));
        let clone = helper.clone();
        if std::thread::available_parallelism().map_or(1, |n| n.get()) >= 2 {
            assert!(format!("{clone:?}").contains("running"), "a clone shares the thread");
        }
        assert_eq!(clone.join(|| 5, || 6), (5, 6));
        drop(helper);
        assert_eq!(clone.join(|| 7, || 8), (7, 8), "the clone keeps it after the original goes");
    }
}
