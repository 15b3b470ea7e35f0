//! Serde helper: a [`Timestamp`] stored as seconds (`f64`) in JSON.
//!
//! Seconds are what a Python reader expects. The round trip is exact for
//! any log shorter than about 10^6 s: f64 resolves 2e-10 s there, finer than
//! the 0.5 ns that `Timestamp::from_secs_f64` rounds to.

use serde::{Deserialize, Deserializer, Serializer};
use terra_core::Timestamp;

/// Serialize as seconds.
pub fn serialize<S: Serializer>(t: &Timestamp, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(t.as_secs_f64())
}

/// Deserialize from seconds; rejects non-finite values.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Timestamp, D::Error> {
    let secs = f64::deserialize(d)?;
    if !secs.is_finite() {
        return Err(serde::de::Error::custom(
            "time must be a finite number of seconds",
        ));
    }
    Ok(Timestamp::from_secs_f64(secs))
}
