//! The sensor noise floor of the array envelope (conventions §10).
//!
//! Each channel gets white Gaussian noise of standard deviation `sigma_c = s_c / 10^(SNR/20)`,
//! `s_c` the channel's standard deviation for the reference wake
//! ([`super::ArrayModel::reference_std`]): a floor of the sensor, not a ratio to the window's
//! own signal, so a far wake drowns as it would in water. Channels and samples are independent:
//! channel c draws from the ChaCha8 stream c of the window's seed.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// Noise standard deviations of every channel at `snr_db` against `reference_std`.
pub fn floor_sigma(reference_std: &[f64], snr_db: f64) -> Vec<f64> {
    let scale = 10f64.powf(snr_db / 20.0);
    reference_std.iter().map(|s| s / scale).collect()
}

/// Adds the floor noise `sigma[c]` to every channel, seeded.
pub fn add_floor_noise(channels: &mut [Vec<f64>], sigma: &[f64], seed: u64) {
    for (c, (samples, &s)) in channels.iter_mut().zip(sigma).enumerate() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(c as u64);
        for x in samples.iter_mut() {
            let z: f64 = StandardNormal.sample(&mut rng);
            *x += s * z;
        }
    }
}

/// What any detector could at best see of a window: `10 log10(sum_c sum_n s_c[n]^2 / sigma_c^2)`
/// over the noise-free channels with their means removed (dB; channels with `sigma_c = 0` are
/// skipped).
pub fn matched_filter_snr_db(clean: &[Vec<f64>], sigma: &[f64]) -> f64 {
    let mut total = 0.0;
    for (x, &s) in clean.iter().zip(sigma) {
        if s <= 0.0 || x.is_empty() {
            continue;
        }
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        total += x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (s * s);
    }
    10.0 * total.log10()
}
