//! The signals that would end strata: each one removes the temporary output files first
//! (exit status 128 + the signal, as a shell reports a process the signal ended) and says
//! so on stderr. The outputs that were there before are untouched, since only a complete
//! set is ever renamed (host/src/outputs.rs).

/// Every signal whose default action ends the process and that a handler may catch
/// (SIGKILL and SIGSTOP cannot be; SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT and SIGTRAP
/// report a fault in the process itself, which no handler can safely continue from).
/// SIGPROF and the real-time signals are left alone: profilers and libraries use them
/// for their own ends, and ending the process on one would break them.
#[cfg(unix)]
fn terminating() -> Vec<libc::c_int> {
    use libc::*;
    let mut signals = vec![
        SIGHUP, SIGINT, SIGQUIT, SIGPIPE, SIGALRM, SIGTERM, SIGUSR1, SIGUSR2, SIGVTALRM, SIGXCPU,
        SIGXFSZ,
    ];
    #[cfg(any(target_os = "linux", target_os = "android"))]
    signals.extend([SIGPOLL, SIGPWR, SIGSTKFLT]);
    signals
}

/// Starts the thread that handles every [`terminating`] signal.
pub fn clean_up_on_signals() {
    strata::outputs::mark_start();
    #[cfg(unix)]
    {
        use signal_hook::consts::SIGPIPE;
        let mut signals = match signal_hook::iterator::Signals::new(terminating()) {
            Ok(signals) => signals,
            Err(e) => {
                eprintln!("strata: warning: no handler for terminating signals ({e})");
                return;
            }
        };
        // A write to a closed pipe raises SIGPIPE in the writing thread and then fails with
        // EPIPE, which `println!` turns into a panic: the writer waits here instead, while
        // the handler thread cleans up and exits (quietly, as the default action would).
        // SAFETY: sleep is async-signal-safe; the action registers after the iterator's,
        // so it runs after the iterator has been woken.
        let _ = unsafe {
            signal_hook::low_level::register(SIGPIPE, || {
                libc::sleep(2);
            })
        };
        std::thread::spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let removed = strata::outputs::remove_temporaries();
                // Not for SIGPIPE: stderr may be the closed pipe, and a closed pipe is how
                // `strata devices | head -1` is meant to end.
                if signal != SIGPIPE || removed > 0 {
                    say_interrupted(signal);
                }
                std::process::exit(128 + signal);
            }
        });
    }
}

#[cfg(unix)]
fn say_interrupted(signal: libc::c_int) {
    use std::io::{IsTerminal, Write};
    let name = signal_hook::low_level::signal_name(signal)
        .map_or_else(|| format!("signal {signal}"), str::to_string);
    let written = match strata::outputs::committed() {
        0 => "no output was written".to_string(),
        n => format!(
            "{} written before it {} kept, the rest not written",
            super::plural(n, "output"),
            if n == 1 { "is" } else { "are" }
        ),
    };
    let mut err = std::io::stderr();
    // The progress bar may have left the cursor mid-line.
    let newline = if err.is_terminal() { "\n" } else { "" };
    let _ = writeln!(
        err,
        "{newline}strata: interrupted by {name}: stopped, its temporary files removed; {written}"
    );
}
