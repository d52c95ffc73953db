//! The named choices of parameters (`--estimator apen`, `"profile": "paper"`):
//! one parser for every such enum, with the names of its JSON form, so that a
//! flag and a config file accept the same words.

use serde::de::DeserializeOwned;

/// Parses `s` as a choice of `what` by the enum's serde names; the error lists
/// them.
///
/// ```
/// use lacuna::characterize::entropy::Estimator;
/// assert_eq!(lacuna::choice::parse::<Estimator>("estimator", "apen"), Ok(Estimator::ApEn));
/// let e = lacuna::choice::parse::<Estimator>("estimator", "magic").unwrap_err();
/// assert_eq!(e, "unknown estimator 'magic': expected one of `binned`, `apen`, `sampen`");
/// ```
pub fn parse<T: DeserializeOwned>(what: &str, s: &str) -> Result<T, String> {
    serde_json::from_value(serde_json::Value::String(s.to_string())).map_err(|e| {
        let e = e.to_string();
        let expected = e.split_once(", expected ").map_or(e.as_str(), |(_, x)| x);
        format!("unknown {what} '{s}': expected {expected}")
    })
}
