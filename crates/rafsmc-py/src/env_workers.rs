//! The vector environment's persistent workers: each owns a contiguous chunk of lanes for the
//! duration of a step, the calling thread steps the last chunk itself, and a worker that has
//! just finished spins briefly before it parks, so back-to-back steps (an RL loop) pay no thread
//! wake-up. A general pool (rayon's) costs three futex wake-ups per call, ~80 µs on this machine:
//! more than stepping 256 arms. No `unsafe`: chunks move in and out of the workers' mutexes by
//! value (a few pointers), and so do the outputs. The first worker appends its chunk's outputs
//! straight into the step's result, which the caller then completes with the other chunks' (its
//! own last): with two threads nothing a worker wrote is copied back across cores (measured
//! here, that copy made a worker's lanes ~15 % slower than the caller's, through the cache lines
//! it had to win back every step).
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a worker spins for the next step before it parks.
const SPIN: Duration = Duration::from_micros(200);

/// A contiguous run of lanes that one thread steps.
pub trait Chunk: Default + Send + 'static {
    /// Lanes in the chunk (its share of the inputs).
    fn len(&self) -> usize;
}

/// What the chunks of a step produce, appended in chunk order.
pub trait Output: Default + Send + 'static {
    /// Empties it, keeping its buffers.
    fn clear(&mut self);
    /// Appends `other`'s rows after its own.
    fn append(&mut self, other: &Self);
}

/// Work for one chunk: runs `step` on it with its slice of the inputs, appending to the output.
pub type StepFn<L, A, O> = dyn Fn(&mut L, &[A], &mut O) -> Result<(), String> + Send + Sync;

struct Job<L, A, O> {
    lanes: L,
    inputs: Vec<A>,
    out: O,
    result: Result<(), String>,
    /// How long the last step of the chunk took.
    busy: Duration,
}

struct Shared<L, A, O> {
    job: Mutex<Job<L, A, O>>,
    /// Bumped by the caller to start step n; the worker answers by setting `done` to n.
    start: AtomicU64,
    done: AtomicU64,
    stop: AtomicBool,
    parked: Mutex<bool>,
    wake: Condvar,
}

/// Workers for the chunks of a batch but the last (which runs on the caller).
pub struct Workers<L: Chunk, A: Send + Copy + 'static, O: Output> {
    shared: Vec<Arc<Shared<L, A, O>>>,
    handles: Vec<JoinHandle<()>>,
    step: Arc<StepFn<L, A, O>>,
    generation: u64,
    /// The calling thread's chunk's outputs (kept, so that its buffers are reused).
    mine: O,
    /// The process that started the workers: a child made by `fork` has none of its threads.
    pid: u32,
}

impl<L: Chunk, A: Send + Copy + 'static, O: Output> Workers<L, A, O> {
    /// `helpers` threads (0: everything on the caller) running `step` on their chunks.
    pub fn new(helpers: usize, step: Arc<StepFn<L, A, O>>) -> Result<Self, String> {
        let mut shared = Vec::with_capacity(helpers);
        let mut handles = Vec::with_capacity(helpers);
        for w in 0..helpers {
            let s = Arc::new(Shared {
                job: Mutex::new(Job {
                    lanes: L::default(),
                    inputs: Vec::new(),
                    out: O::default(),
                    result: Ok(()),
                    busy: Duration::ZERO,
                }),
                start: AtomicU64::new(0),
                done: AtomicU64::new(0),
                stop: AtomicBool::new(false),
                parked: Mutex::new(false),
                wake: Condvar::new(),
            });
            let (s2, f) = (Arc::clone(&s), Arc::clone(&step));
            let h = std::thread::Builder::new()
                .name(format!("rafsmc-env-{}", w + 1))
                .spawn(move || worker_loop(&s2, &*f))
                .map_err(|e| format!("could not start an env worker thread: {e}"))?;
            shared.push(s);
            handles.push(h);
        }
        Ok(Workers { shared, handles, step, generation: 0, mine: O::default(), pid: std::process::id() })
    }

    /// In a child made by `fork`: fresh workers for this process. The inherited ones are leaked,
    /// not dropped (their threads do not exist here, so joining them would never return). Between
    /// steps every chunk is with the caller, so nothing is lost with them.
    fn respawn_after_fork(&mut self) -> Result<(), String> {
        let fresh = Workers::new(self.shared.len(), Arc::clone(&self.step))?;
        std::mem::forget(std::mem::replace(self, fresh));
        Ok(())
    }

    /// Steps `chunks[c]` with its slice of `inputs` (the chunks' lengths in turn): chunks
    /// `0..helpers` on the workers, the last on this thread. Returns `fin` (empty; give it the
    /// capacity of the whole step) with every chunk's outputs appended in chunk order, and adds
    /// how long chunk `c` took to `busy[c]`. `chunks.len()` and `busy.len()` are `helpers + 1`.
    pub fn run(
        &mut self,
        chunks: &mut [L],
        inputs: &[A],
        mut fin: O,
        busy: &mut [Duration],
    ) -> Result<O, String> {
        if self.pid != std::process::id() {
            self.respawn_after_fork()?;
        }
        let helpers = self.shared.len();
        debug_assert_eq!(chunks.len(), helpers + 1);
        self.generation += 1;
        let g = self.generation;
        let mut offset = 0;
        for (w, s) in self.shared.iter().enumerate() {
            let lanes = std::mem::take(&mut chunks[w]);
            let n = lanes.len();
            {
                let mut job = s.job.lock().map_err(|_| "an env worker panicked".to_string())?;
                job.lanes = lanes;
                job.inputs.clear();
                job.inputs.extend_from_slice(&inputs[offset..offset + n]);
                if w == 0 {
                    // The first chunk's outputs are the result's first rows: written in place.
                    job.out = std::mem::take(&mut fin);
                }
            }
            offset += n;
            s.start.store(g, Ordering::Release);
            let mut parked = s.parked.lock().map_err(|_| "an env worker panicked".to_string())?;
            if *parked {
                *parked = false;
                s.wake.notify_one();
            }
        }
        let mine = if helpers == 0 { &mut fin } else { &mut self.mine };
        mine.clear();
        let t0 = Instant::now();
        let mut result = (self.step)(&mut chunks[helpers], &inputs[offset..], mine);
        busy[helpers] += t0.elapsed();
        for (w, s) in self.shared.iter().enumerate() {
            let t0 = Instant::now();
            while s.done.load(Ordering::Acquire) != g {
                if t0.elapsed() < SPIN {
                    std::hint::spin_loop();
                } else {
                    std::thread::yield_now();
                }
            }
            let mut job = s.job.lock().map_err(|_| "an env worker panicked".to_string())?;
            chunks[w] = std::mem::take(&mut job.lanes);
            busy[w] += job.busy;
            if w == 0 {
                fin = std::mem::take(&mut job.out);
            } else {
                fin.append(&job.out);
            }
            if result.is_ok() {
                result = std::mem::replace(&mut job.result, Ok(()));
            }
        }
        if helpers > 0 {
            fin.append(&self.mine);
        }
        result.map(|_| fin)
    }
}

fn worker_loop<L, A, O: Output>(s: &Shared<L, A, O>, step: &StepFn<L, A, O>) {
    let mut seen = 0;
    loop {
        let t0 = Instant::now();
        loop {
            if s.stop.load(Ordering::Acquire) {
                return;
            }
            if s.start.load(Ordering::Acquire) != seen {
                break;
            }
            if t0.elapsed() < SPIN {
                std::hint::spin_loop();
                continue;
            }
            // Park until the caller starts a step (it notifies when `parked` is set).
            let Ok(mut parked) = s.parked.lock() else { return };
            *parked = true;
            while *parked && s.start.load(Ordering::Acquire) == seen && !s.stop.load(Ordering::Acquire) {
                parked = match s.wake.wait(parked) {
                    Ok(p) => p,
                    Err(_) => return,
                };
            }
            *parked = false;
        }
        let g = s.start.load(Ordering::Acquire);
        {
            let Ok(mut job) = s.job.lock() else { return };
            let job = &mut *job;
            let mut out = std::mem::take(&mut job.out);
            out.clear();
            let t0 = Instant::now();
            // A panic must not leave the caller waiting for `done` forever.
            job.result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                step(&mut job.lanes, &job.inputs, &mut out)
            }))
            .unwrap_or_else(|_| Err("an env worker panicked".into()));
            job.busy = t0.elapsed();
            job.out = out;
        }
        seen = g;
        s.done.store(g, Ordering::Release);
    }
}

impl<L: Chunk, A: Send + Copy + 'static, O: Output> Drop for Workers<L, A, O> {
    fn drop(&mut self) {
        for s in &self.shared {
            s.stop.store(true, Ordering::Release);
            if let Ok(mut parked) = s.parked.lock() {
                *parked = false;
                s.wake.notify_one();
            }
        }
        for h in self.handles.drain(..) {
            let _ = h.join();
        }
    }
}
