//! A stop request shared between a signal handler (or any other thread) and a running simulation,
//! so that Ctrl-C or `kill` ends a logged run with a complete, valid log instead of a torn file.
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use crate::Error;

/// SIGINT's number (Ctrl-C).
pub const SIGINT: usize = 2;
/// SIGTERM's number (`kill`).
pub const SIGTERM: usize = 15;

/// A cloneable stop request: [`raise`](Self::raise) sets it, runs poll it with
/// [`signal`](Self::signal) once per logged sample and stop cleanly.
///
/// ```
/// let stop = rafsmc::Interrupt::new();
/// assert_eq!(stop.signal(), None);
/// stop.raise(rafsmc::interrupt::SIGTERM);
/// assert_eq!(stop.signal_name(), Some("SIGTERM"));
/// assert_eq!(stop.exit_code(), Some(143));
/// ```
#[derive(Debug, Clone, Default)]
pub struct Interrupt {
    signal: Arc<AtomicUsize>,
    armed: Arc<AtomicBool>,
}

/// Two handles are equal when they share one request.
impl PartialEq for Interrupt {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.signal, &other.signal)
    }
}

impl Interrupt {
    /// A request that nothing has raised yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Requests a stop, as signal number `signal` would.
    pub fn raise(&self, signal: usize) {
        self.signal.store(signal, Ordering::SeqCst);
        self.armed.store(true, Ordering::SeqCst);
    }

    /// The signal number that requested a stop, if any.
    #[inline]
    pub fn signal(&self) -> Option<usize> {
        match self.signal.load(Ordering::Relaxed) {
            0 => None,
            s => Some(s),
        }
    }

    /// `"SIGINT"`, `"SIGTERM"` or `"signal N"` once a stop was requested.
    pub fn signal_name(&self) -> Option<&'static str> {
        self.signal().map(|s| match s {
            SIGINT => "SIGINT",
            SIGTERM => "SIGTERM",
            _ => "a signal",
        })
    }

    /// The shell's exit code for a process ended by that signal: 128 + its number (130, 143).
    pub fn exit_code(&self) -> Option<u8> {
        self.signal().map(|s| (128 + s).min(255) as u8)
    }

    /// Routes SIGINT and SIGTERM of this process to this request (Unix; elsewhere nothing is
    /// installed). A second signal while the first is being handled ends the process at once with
    /// the usual exit code, so a stuck shutdown can still be interrupted.
    pub fn install_signal_handlers(&self) -> Result<(), Error> {
        #[cfg(unix)]
        for sig in [SIGINT, SIGTERM] {
            let fail = |e: std::io::Error| Error::Io { path: format!("signal handler {sig}"), source: e };
            let n = sig as i32;
            // Registered first, so it sees the flag as it was before this signal set it.
            signal_hook::flag::register_conditional_shutdown(n, 128 + n, Arc::clone(&self.armed))
                .map_err(fail)?;
            signal_hook::flag::register_usize(n, Arc::clone(&self.signal), sig).map_err(fail)?;
            signal_hook::flag::register(n, Arc::clone(&self.armed)).map_err(fail)?;
        }
        Ok(())
    }
}
