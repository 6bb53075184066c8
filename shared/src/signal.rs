//! A multi-channel signal sampled at a fixed period.
//!
//! `Signal` stores `channels × len` samples channel-major: channel `j` is the
//! contiguous slice `data[j·len .. (j+1)·len]`, because every algorithm of the
//! system (DMP fit, ILC update, error filter) works one DOF at a time. Sample
//! `n` of every channel is at time `t_n = n · period_s`.
//!
//! Units are those of the quantity stored (rad for joint angles, N·m for the
//! arm's torques, kPa for pressure differences); the type does not know them,
//! the field or function that holds a `Signal` says which.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A `channels × len` signal sampled every `period_s` seconds, channel-major.
///
/// Invariant: `channels × len` samples are stored. Decoding checks it, so a
/// record from the network cannot make [`Signal::channel`] panic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SignalParts")]
pub struct Signal {
    channels: usize,
    len: usize,
    period_s: f64,
    data: Vec<f64>,
}

/// A decoded signal whose sample count is not `channels × len`.
#[derive(Debug, Error, PartialEq, Eq)]
#[error("signal of {channels} channels × {len} samples holds {got} values")]
pub struct SignalShapeError {
    /// Channels claimed.
    pub channels: usize,
    /// Samples per channel claimed.
    pub len: usize,
    /// Values present.
    pub got: usize,
}

/// A signal as decoded, before its shape is checked.
#[derive(Deserialize)]
struct SignalParts {
    channels: usize,
    len: usize,
    period_s: f64,
    data: Vec<f64>,
}

impl TryFrom<SignalParts> for Signal {
    type Error = SignalShapeError;

    fn try_from(p: SignalParts) -> Result<Self, SignalShapeError> {
        if p.channels.checked_mul(p.len) != Some(p.data.len()) {
            return Err(SignalShapeError {
                channels: p.channels,
                len: p.len,
                got: p.data.len(),
            });
        }
        Ok(Self {
            channels: p.channels,
            len: p.len,
            period_s: p.period_s,
            data: p.data,
        })
    }
}

impl Signal {
    /// An all-zero signal.
    #[must_use]
    pub fn zeros(channels: usize, len: usize, period_s: f64) -> Self {
        Self {
            channels,
            len,
            period_s,
            data: vec![0.0; channels * len],
        }
    }

    /// Builds a signal from one `Vec` per channel; `None` if the channels are
    /// not all of one length or there are none.
    #[must_use]
    pub fn from_channels(channels: &[Vec<f64>], period_s: f64) -> Option<Self> {
        let len = channels.first()?.len();
        if channels.iter().any(|c| c.len() != len) {
            return None;
        }
        Some(Self {
            channels: channels.len(),
            len,
            period_s,
            data: channels.concat(),
        })
    }

    /// Number of channels (DOF).
    #[must_use]
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Number of samples per channel.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the signal has no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Sampling period in seconds.
    #[must_use]
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Duration from the first to the last sample, `(len − 1) · period_s`.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.len.saturating_sub(1) as f64 * self.period_s
    }

    /// Channel `j` as a slice.
    ///
    /// # Panics
    /// If `j >= channels()`.
    #[must_use]
    pub fn channel(&self, j: usize) -> &[f64] {
        &self.data[j * self.len..(j + 1) * self.len]
    }

    /// Channel `j` as a mutable slice.
    ///
    /// # Panics
    /// If `j >= channels()`.
    pub fn channel_mut(&mut self, j: usize) -> &mut [f64] {
        &mut self.data[j * self.len..(j + 1) * self.len]
    }

    /// Sample `n` of channel `j`.
    #[must_use]
    pub fn at(&self, j: usize, n: usize) -> f64 {
        self.data[j * self.len + n]
    }

    /// Sets sample `n` of channel `j`.
    pub fn set(&mut self, j: usize, n: usize, value: f64) {
        self.data[j * self.len + n] = value;
    }

    /// All samples, channel-major.
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// All samples, channel-major, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data
    }

    /// Mean over channels and samples of `(self − other)²`: the tracking MSE
    /// when `self` is the reference and `other` the measurement.
    ///
    /// # Panics
    /// If the shapes differ.
    #[must_use]
    pub fn mse(&self, other: &Signal) -> f64 {
        assert_eq!(
            (self.channels, self.len),
            (other.channels, other.len),
            "Signal::mse: shapes differ"
        );
        if self.data.is_empty() {
            return 0.0;
        }
        let sum: f64 = self
            .data
            .iter()
            .zip(&other.data)
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        sum / self.data.len() as f64
    }

    /// True when every sample is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.data.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decoding_refuses_a_sample_count_that_is_not_channels_times_len() {
        let good = Signal::from_channels(&[vec![1.0, 2.0], vec![3.0, 4.0]], 0.02).expect("shape");
        let json = serde_json::to_string(&good).expect("json");
        assert_eq!(
            serde_json::from_str::<Signal>(&json).expect("decodes"),
            good
        );
        for (channels, len, n) in [(2usize, 1000usize, 0usize), (2, 2, 3), (usize::MAX, 2, 2)] {
            let forged = format!(
                r#"{{"channels":{channels},"len":{len},"period_s":0.02,"data":{:?}}}"#,
                vec![0.0; n]
            );
            let err = serde_json::from_str::<Signal>(&forged).expect_err("refused");
            assert!(
                err.to_string().contains(&format!("holds {n} values")),
                "{err}"
            );
        }
    }

    #[test]
    fn channel_major_layout_and_mse() {
        let a = Signal::from_channels(&[vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]], 0.02)
            .expect("equal lengths");
        assert_eq!(a.channel(1), &[4.0, 5.0, 6.0]);
        assert_eq!(a.at(0, 2), 3.0);
        let mut b = a.clone();
        b.set(1, 0, 6.0);
        assert!((a.mse(&b) - 4.0 / 6.0).abs() < 1e-15);
        assert!((a.duration_s() - 0.04).abs() < 1e-15);
        assert!(Signal::from_channels(&[vec![1.0], vec![]], 0.1).is_none());
    }
}
