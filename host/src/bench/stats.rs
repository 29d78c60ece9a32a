//! Median, mean, min and max of a series of times, in milliseconds.

use std::time::Duration;

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub median: f64,
    pub mean: f64,
    pub min: f64,
    pub max: f64,
    /// How many times the summary is over.
    pub n: usize,
}

impl Summary {
    /// None for an empty series.
    pub fn of_ms(xs: &[f64]) -> Option<Summary> {
        if xs.is_empty() {
            return None;
        }
        let mut v = xs.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            (v[n / 2 - 1] + v[n / 2]) / 2.0
        };
        Some(Summary {
            median,
            mean: v.iter().sum::<f64>() / n as f64,
            min: v[0],
            max: v[n - 1],
            n,
        })
    }

    pub fn of(xs: &[Duration]) -> Option<Summary> {
        let ms: Vec<f64> = xs.iter().map(|d| d.as_secs_f64() * 1e3).collect();
        Summary::of_ms(&ms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_series() {
        let s = Summary::of_ms(&[3.0, 1.0, 2.0]).unwrap();
        assert_eq!(
            (s.median, s.mean, s.min, s.max, s.n),
            (2.0, 2.0, 1.0, 3.0, 3)
        );
        let s = Summary::of_ms(&[4.0, 1.0, 2.0, 3.0]).unwrap();
        assert_eq!((s.median, s.mean), (2.5, 2.5));
        assert!(Summary::of_ms(&[]).is_none());
    }
}
