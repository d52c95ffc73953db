//! The binary's argument structs, one per stage, and the commands that use them.
//! Only `src/main.rs` declares this module: the library never sees clap.
//!
//! Every parameter flag is declared once, in a [`stage_args!`] table, next to the
//! line that sets its stage's `Params` (see `params.rs`); the defaults in the help
//! text come from the library's `Default` impls.

pub mod calibrate;
pub mod detect;
pub mod eval;
pub mod params;
pub mod synth;
pub mod train;

use anyhow::{Context, Result, bail};

/// Declares a clap argument struct whose flags each say, in the same entry, how
/// they set the target `Params`:
///
/// ```text
/// stage_args! {
///     /// Doc of the struct.
///     #[command(next_help_heading = "Input")]
///     pub struct ReadArgs => io::ReadParams {
///         /// Help text [default: ...].
///         #[arg(long)]
///         channel: Option<String> => |p, v| p.channel = Some(v),
///     }
/// }
/// ```
///
/// Every field is an `Option`: `apply(&self, &mut Params)` runs the entry's
/// statement (with `p` the params and `v` the given value) only for the flags on
/// the command line, so a `--config` file or the defaults keep the rest. The
/// statement may use `?` (the errors are one line, exit status 2).
macro_rules! stage_args {
    (
        $(#[$smeta:meta])*
        $vis:vis struct $name:ident => $target:ty {
            $(
                $(#[$fmeta:meta])*
                $field:ident : Option<$ty:ty> => |$p:ident, $v:ident| $body:expr
            ),* $(,)?
        }
    ) => {
        #[derive(clap::Args, Debug, Clone, Default)]
        $(#[$smeta])*
        $vis struct $name {
            $( $(#[$fmeta])* pub $field: Option<$ty>, )*
        }

        impl $name {
            /// Sets the parameters whose flag was given.
            pub fn apply(&self, params: &mut $target) -> anyhow::Result<()> {
                $(
                    if let Some($v) = self.$field.clone() {
                        let $p = &mut *params;
                        $body;
                    }
                )*
                Ok(())
            }
        }
    };
}
pub(crate) use stage_args;

/// On SIGINT, SIGTERM or SIGHUP: remove the run's temporary files
/// (`lacuna::io::atomic`) and exit with status 128 + the signal number, as a
/// shell reports a process the signal killed.
pub fn remove_temporaries_on_signals() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
            std::thread::spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    lacuna::io::atomic::remove_all_and_refuse_new();
                    std::process::exit(128 + signal);
                }
            });
        }
    }
}

/// `what [default: value]`, for help texts whose default comes from a `Default`.
pub fn dflt(what: &str, value: impl std::fmt::Display) -> String {
    format!("{what} [default: {value}]")
}

/// [`dflt`] for an optional default (`off` when `None`).
pub fn dflt_opt<T: std::fmt::Display>(what: &str, value: Option<T>) -> String {
    match value {
        Some(v) => dflt(what, v),
        None => dflt(what, "off"),
    }
}

/// Parses a flag's value with `FromStr`; the error names the flag.
pub fn parse_flag<T: std::str::FromStr>(flag: &str, value: &str) -> Result<T>
where
    T::Err: std::fmt::Display,
{
    value
        .parse::<T>()
        .map_err(|e| anyhow::anyhow!("--{flag}: {e}"))
}

/// A named choice (`--estimator apen`), by the names of its JSON form.
pub fn parse_choice<T: serde::de::DeserializeOwned>(flag: &str, value: &str) -> Result<T> {
    lacuna::choice::parse(&format!("--{flag} value"), value).map_err(anyhow::Error::msg)
}

/// A number, or `off` for `None`.
pub fn number_or_off(flag: &str, value: &str) -> Result<Option<f64>> {
    match value {
        "off" => Ok(None),
        s => Ok(Some(s.parse().with_context(|| {
            format!("--{flag}: '{s}' is not a number or off")
        })?)),
    }
}

/// A comma-separated list of numbers.
pub fn parse_numbers(flag: &str, value: &str) -> Result<Vec<f64>> {
    value
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .with_context(|| format!("--{flag}: '{}' is not a number", t.trim()))
        })
        .collect()
}

/// `X,Y,Z` as three numbers, for `--viewpoint`.
pub fn parse_viewpoint(s: &str) -> Result<[f64; 3]> {
    parse_xyz("viewpoint", s)
}

/// `X,Y,Z` as three finite numbers; the errors name `--flag`.
pub fn parse_xyz(flag: &str, s: &str) -> Result<[f64; 3]> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        bail!("--{flag} takes X,Y,Z, got '{s}'");
    }
    let mut v = [0.0; 3];
    for (slot, p) in v.iter_mut().zip(parts) {
        *slot = p
            .trim()
            .parse()
            .with_context(|| format!("--{flag}: '{p}' is not a number"))?;
    }
    Ok(v)
}
