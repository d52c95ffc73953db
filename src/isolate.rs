//! Panic isolation: a panic while one input is processed (in a reader, a stage,
//! a worker thread, a writer) becomes that input's error, so one bad file never
//! stops a batch.
//!
//! * [`catch`] runs a closure and turns a panic into an [`InternalError`] whose
//!   one-line `Display` names what panicked and where;
//! * [`install_quiet_hook`] (called once by the binary) replaces the default panic
//!   hook, which would print several lines on stderr, by one that only records
//!   the panic's location for [`catch`];
//! * [`inject`] is the test-only fault injection point: with the environment
//!   variable `LACUNA_INJECT_PANIC=<stage>:<file name>` set, the stage `stage`
//!   (`read`, `detect`, `index`, `characterize`, `write`) panics while it works
//!   on the input whose file name (or full name) is `<file name>`. The variable
//!   is read once; nothing happens when it is unset.
//!
//! Which input a thread works on is a thread-local set by [`working_on`]; a
//! thread spawned by a stage carries it over with [`Context`].
//!
//! ```
//! let r: Result<u32, _> = lacuna::isolate::catch("demo", || panic!("boom"));
//! assert!(r.unwrap_err().to_string().contains("boom"));
//! assert_eq!(lacuna::isolate::catch("demo", || 7).unwrap(), 7);
//! ```

use std::cell::{Cell, RefCell};
use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Mutex, OnceLock};

use thiserror::Error;

/// The environment variable of the test-only fault injection hook.
pub const INJECT_VAR: &str = "LACUNA_INJECT_PANIC";

/// A panic caught while processing one input.
#[derive(Debug, Clone, Error, PartialEq, Eq)]
#[error("internal error in {stage}: {message} (a bug in lacuna; please report it with the input)")]
pub struct InternalError {
    /// What was running (`read`, `detect`, ...).
    pub stage: String,
    /// The panic message, with its source location when known.
    pub message: String,
}

thread_local! {
    static CURRENT: RefCell<Option<String>> = const { RefCell::new(None) };
    static CATCHING: Cell<usize> = const { Cell::new(0) };
}

/// Panics recorded by the quiet hook: (the input the panicking thread worked
/// on, `message at file:line`). A stage's helper thread carries its input, so
/// [`catch`] in the stage finds the helper's panic too.
static RECORDED: Mutex<Vec<(Option<String>, String)>> = Mutex::new(Vec::new());

fn payload_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic with a non-text payload".into())
}

fn recorded() -> std::sync::MutexGuard<'static, Vec<(Option<String>, String)>> {
    RECORDED.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `f`; a panic in it (or in a scoped thread it joins) becomes an
/// [`InternalError`] for `stage`.
pub fn catch<T>(stage: &str, f: impl FnOnce() -> T) -> Result<T, InternalError> {
    CATCHING.with(|c| c.set(c.get() + 1));
    let result = catch_unwind(AssertUnwindSafe(f));
    CATCHING.with(|c| c.set(c.get() - 1));
    result.map_err(|payload| {
        let text = payload_text(payload.as_ref());
        let key = CURRENT.with(|c| c.borrow().clone());
        let mut first = None;
        recorded().retain(|(k, line)| {
            if *k != key {
                return true;
            }
            first.get_or_insert_with(|| line.clone());
            false
        });
        let message = match first {
            // a scoped thread's panic is re-raised as "a scoped thread
            // panicked": the recorded first panic says more
            Some(line) if !line.starts_with(&text) => format!("{text}: {line}"),
            Some(line) => line,
            None => text,
        };
        InternalError {
            stage: stage.to_string(),
            message: crate::io::one_line(message),
        }
    })
}

/// Replaces the default panic hook (several lines on stderr, a backtrace hint) by
/// one that records `message at file:line` for [`catch`]; call it once, from a
/// binary. A panic outside [`catch`], on a thread working on no input, prints
/// that one line on stderr.
pub fn install_quiet_hook() {
    std::panic::set_hook(Box::new(|info| {
        let text = payload_text(info.payload());
        let line = match info.location() {
            Some(l) => format!("{text} at {}:{}", l.file(), l.line()),
            None => text,
        };
        let key = CURRENT.with(|c| c.borrow().clone());
        if key.is_none() && CATCHING.with(Cell::get) == 0 {
            let _ = writeln!(std::io::stderr(), "panic: {line}");
        } else {
            recorded().push((key, line));
        }
    }));
}

/// Marks the calling thread as working on input `name` until the guard drops.
pub fn working_on(name: &str) -> Guard {
    let previous = CURRENT.with(|c| c.borrow_mut().replace(name.to_string()));
    Guard { previous }
}

/// Restores the previous input of the thread when dropped.
#[derive(Debug)]
pub struct Guard {
    previous: Option<String>,
}

impl Drop for Guard {
    fn drop(&mut self) {
        let previous = self.previous.take();
        CURRENT.with(|c| *c.borrow_mut() = previous);
    }
}

/// The input the calling thread works on, to carry into a thread it spawns.
#[derive(Debug, Clone, Default)]
pub struct Context(Option<String>);

impl Context {
    /// The calling thread's context.
    pub fn current() -> Context {
        Context(CURRENT.with(|c| c.borrow().clone()))
    }

    /// Makes this context the calling thread's, until the guard drops.
    pub fn enter(&self) -> Guard {
        let previous = CURRENT.with(|c| std::mem::replace(&mut *c.borrow_mut(), self.0.clone()));
        Guard { previous }
    }
}

fn injected() -> Option<&'static (String, String)> {
    static SPEC: OnceLock<Option<(String, String)>> = OnceLock::new();
    SPEC.get_or_init(|| {
        let v = std::env::var(INJECT_VAR).ok()?;
        let (stage, name) = v.split_once(':')?;
        Some((stage.to_string(), name.to_string()))
    })
    .as_ref()
}

/// The fault injection point of stage `stage` (see the module docs): panics
/// when `LACUNA_INJECT_PANIC` names this stage and the thread's input.
pub fn inject(stage: &str) {
    let Some((s, name)) = injected() else {
        return;
    };
    if s != stage {
        return;
    }
    let hit = CURRENT.with(|c| {
        c.borrow().as_deref().is_some_and(|cur| {
            cur == name
                || std::path::Path::new(cur)
                    .file_name()
                    .is_some_and(|f| f == name.as_str())
        })
    });
    if hit {
        panic!("injected panic in {stage} ({INJECT_VAR})");
    }
}
