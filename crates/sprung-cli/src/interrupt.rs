//! SIGINT and SIGTERM as a flag that the run loop reads between steps (signal-hook), and
//! SIGPIPE back to its default so that a closed stdout (`sprung check ... | head -1`) ends
//! the process quietly instead of panicking in `println!`.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

static SIGNAL: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

/// Installs the handlers (once). A second SIGINT or SIGTERM while the first is pending ends
/// the process at once with the conventional status.
pub fn install() {
    #[cfg(unix)]
    // SAFETY: setting SIGPIPE to its default disposition before any thread starts; no
    // handler code runs in this process for it.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let flag = SIGNAL.get_or_init(|| Arc::new(AtomicUsize::new(0)));
    let pending = Arc::new(std::sync::atomic::AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // The conditional default first: it fires only when a signal is already pending.
        let _ = signal_hook::flag::register_conditional_default(sig, Arc::clone(&pending));
        let _ = signal_hook::flag::register(sig, Arc::clone(&pending));
        let _ = signal_hook::flag::register_usize(sig, Arc::clone(flag), sig as usize);
    }
}

/// The signal received so far, if any (SIGINT = 2, SIGTERM = 15).
pub fn pending() -> Option<i32> {
    let s = SIGNAL.get()?.load(Ordering::Relaxed);
    (s != 0).then_some(s as i32)
}

/// The name of a signal the run stops on.
pub fn name(sig: i32) -> &'static str {
    match sig {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// The exit status of a run stopped by `sig`: 128 + the signal (130 for SIGINT, 143 for
/// SIGTERM).
pub fn exit_status(sig: i32) -> u8 {
    (128 + sig).clamp(0, 255) as u8
}
