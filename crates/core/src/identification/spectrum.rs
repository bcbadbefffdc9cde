//! The low-pass cutoff from the accelerations' spectrum.
//!
//! The acceleration is the second difference of the positions. The position sensor's noise
//! (white in `q`: quantisation, electrical noise) reaches it through the two differences'
//! power gain `|D(w)|^4` (`D` the 5-point stencil's response, about `w^2` per difference), so
//! it rises steeply toward the band edge, where it dominates whatever the arm does. Its level
//! is read off the top third-octave band, and the noise's spectrum is that level times the
//! gain. A band carries signal when its power is more than twice the noise's there (signal
//! above noise: the Wiener filter keeps exactly those); a joint's cutoff is the upper edge of
//! its highest such band. A motion with several bands (the reference's harmonics, a
//! closed-loop resonance) keeps them all, where the spectrum's minimum alone would cut at the
//! first dip.
//!
//! One cutoff serves every joint (the torque of each joint depends on every joint's
//! acceleration, so the regression needs one filter on all signals): the median of the
//! joints' (the upper one for an even count). Measured on four arms with realistic sensors,
//! the joints' cutoffs cluster, with an outlier where a light joint's acceleration carries
//! real but negligible high-frequency content (a UR10's last wrist at 271 Hz against 3-13 Hz
//! for the others): the highest would pass every other joint's noise (held-out residual 15 N m
//! against 2.4 N m at the shoulder), the lowest would cut most joints' motion.
//!
//! Signal up to the band below the top (a noise-free log: what the top band holds is motion,
//! and nothing below falls under it): no filter.

use rustfft::{num_complex::Complex, FftPlanner};

use super::signal::derivative;
use super::IdentError;

/// Bands per octave.
const BANDS_PER_OCTAVE: f64 = 3.0;

/// The cutoff (Hz; `None`: no filter) and every joint's own (Hz; infinite: none), from the position
/// channels sampled every `h` s.
pub fn cutoff_from_accelerations(
    positions: &[&[f64]],
    h: f64,
) -> Result<(Option<f64>, Vec<f64>), IdentError> {
    let Some(first) = positions.first() else {
        return Err(IdentError::Length {
            what: "position channels".into(),
            got: 0,
            expected: "at least one".into(),
        });
    };
    let len = first.len();
    if len < 64 {
        return Err(IdentError::Length {
            what: "the log".into(),
            got: len,
            expected: "at least 64 samples for a spectrum".into(),
        });
    }
    let fs = 1.0 / h;
    // Drop the stencils' edge samples (two differences of five points).
    let m = len - 8;
    let fft = FftPlanner::<f64>::new().plan_fft_forward(m);
    let mut v = vec![0.0; len];
    let mut a = vec![0.0; len];
    let mut buf = vec![Complex::new(0.0, 0.0); m];
    let f_lo = 2.0 * fs / m as f64;
    let f_hi = 0.5 * fs;
    let step = 2f64.powf(1.0 / BANDS_PER_OCTAVE);
    let mut cutoffs = Vec::with_capacity(positions.len());
    for q in positions {
        derivative(q, h, &mut v)?;
        derivative(&v, h, &mut a)?;
        let x = &a[4..len - 4];
        // Detrend (least-squares line), Hann window.
        let mean = x.iter().sum::<f64>() / m as f64;
        let kbar = 0.5 * (m as f64 - 1.0);
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for (k, y) in x.iter().enumerate() {
            let dk = k as f64 - kbar;
            sxy += dk * (y - mean);
            sxx += dk * dk;
        }
        let slope = sxy / sxx;
        for (k, (b, y)) in buf.iter_mut().zip(x).enumerate() {
            let w = 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / m as f64).cos();
            *b = Complex::new((y - mean - slope * (k as f64 - kbar)) * w, 0.0);
        }
        fft.process(&mut buf);
        // Band averages, lowest band first: the spectrum, and the power gain `|D|^4` of the two
        // 5-point differences (`D(w) = (8 sin wh - sin 2wh) / 6h`) that white position noise
        // goes through.
        let gain = |k: usize| {
            let w = std::f64::consts::TAU * k as f64 / (m as f64 * h);
            ((8.0 * (w * h).sin() - (2.0 * w * h).sin()) / (6.0 * h)).powi(4)
        };
        let mut bands: Vec<(f64, f64, f64)> = Vec::new();
        let mut lo = f_lo;
        while lo * step <= f_hi {
            let (k0, k1) = (
                (lo * m as f64 / fs).ceil() as usize,
                ((lo * step) * m as f64 / fs).ceil() as usize,
            );
            if k1 > k0 {
                let c = (k1 - k0) as f64;
                let p = buf[k0..k1].iter().map(|c| c.norm_sqr()).sum::<f64>() / c;
                let g = (k0..k1).map(gain).sum::<f64>() / c;
                bands.push((lo * step, p, g));
            }
            lo *= step;
        }
        // The noise level from the top band (noise there, by the premise), through the gain;
        // the joint's cutoff is the upper edge of the highest band below it whose power is more
        // than twice the noise's (signal above noise).
        let top = bands.len().saturating_sub(1);
        let level = bands
            .get(top)
            .map_or(0.0, |b| if b.2 > 0.0 { b.1 / b.2 } else { 0.0 });
        let above = bands[..top].iter().rposition(|b| b.1 > 2.0 * level * b.2);
        cutoffs.push(match above {
            Some(k) if k + 1 == top => f64::INFINITY,
            Some(k) => bands[k].0,
            None => bands.first().map_or(f64::INFINITY, |b| b.0),
        });
    }
    let mut sorted = cutoffs.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let cutoff = (median.is_finite() && median < 0.45 * fs).then_some(median);
    Ok((cutoff, cutoffs))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};
    use std::f64::consts::TAU;

    /// 20 s at 1 kHz of a motion with content at 0.5-3 Hz, optionally with white position
    /// noise of standard deviation `sigma` (rad).
    fn positions(sigma: f64, seed: u64) -> Vec<f64> {
        let h = 1e-3;
        let noise = Normal::new(0.0, sigma.max(1e-300)).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..20_000)
            .map(|k| {
                let t = k as f64 * h;
                let x = 0.8 * (TAU * 0.5 * t).sin()
                    + 0.3 * (TAU * 1.5 * t + 0.4).sin()
                    + 0.1 * (TAU * 3.0 * t).cos();
                x + if sigma > 0.0 {
                    noise.sample(&mut rng)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Where signal and noise cross in the acceleration: the signal's amplitude at `f` is
    /// `a (2 pi f)^2` up to 3 Hz and nothing above; the noise's PSD in the acceleration is
    /// `2 sigma^2 h (2 pi f)^4` (white position noise through two differences), so a noisy
    /// log's minimum lies above the motion (> 3 Hz) and far below the band edge. Without
    /// noise only rounding (1e-16 of the positions, through the same `f^4`) meets the window's
    /// leakage, far above the motion: no filter, or one whose gain at 3 Hz differs from 1 by
    /// `(3 / f_c)^8 < 1e-10`.
    #[test]
    fn the_cutoff_lies_between_the_motion_and_the_noise() {
        let h = 1e-3;
        let clean = positions(0.0, 1);
        let (c, minima) = cutoff_from_accelerations(&[&clean], h).unwrap();
        assert!(c.is_none_or(|c| (3.0 / c).powi(8) < 1e-10), "{minima:?}");
        let noisy = positions(1e-5, 2);
        let (c, _) = cutoff_from_accelerations(&[&noisy], h).unwrap();
        let c = c.expect("a noisy log is filtered");
        assert!(c > 3.0 && c < 100.0, "{c}");
        let clean_c = cutoff_from_accelerations(&[&clean], h).unwrap().0;
        assert!(clean_c.is_none_or(|f| f > c), "{clean_c:?} vs {c}");
        // More noise, a lower cutoff (the noise's rise starts earlier).
        let noisier = positions(1e-3, 3);
        let (c2, _) = cutoff_from_accelerations(&[&noisier], h).unwrap();
        assert!(c2.unwrap() < c, "{c2:?} vs {c}");
        // The (upper) median of the joints' cutoffs.
        let (c3, m3) = cutoff_from_accelerations(&[&noisier, &noisy], h).unwrap();
        assert_eq!(c3, Some(c), "{m3:?}");
        let (c4, m4) = cutoff_from_accelerations(&[&noisier, &noisy, &noisier], h).unwrap();
        assert_eq!(c4, c2, "{m4:?}");
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(cutoff_from_accelerations(&[], 1e-3).is_err());
        assert!(cutoff_from_accelerations(&[&[0.0; 10]], 1e-3).is_err());
    }
}
