//! A trained regime model for the array: softmax regression (no hidden layer) or a
//! one-hidden-layer tanh network over the standardized array features, trained by Adam on
//! seeded mini-batches with cross-entropy and a little weight decay. Deterministic: seeded
//! initialization and shuffles, and the batch's gradient summed in a fixed order.
//!
//! The inputs are `z_j = clamp((x_j - center_j) / std_j, -Z_LIMIT, Z_LIMIT)`, and 0 for a
//! feature the window does not have (a faulty channel's): the mean, so a missing feature pulls
//! no way. The training set holds every draw twice, as read and with one channel dead, so a
//! dead channel's pattern of missing features is one the model has seen.

use classifier_core::WakeLabel;
use classifier_core::array::ArrayFeatures;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Labels the model tells apart.
pub const CLASSES: usize = WakeLabel::ALL.len();

/// A standardized input's magnitude is clamped to this many standard deviations: a wild
/// feature cannot saturate every hidden unit.
pub const Z_LIMIT: f32 = 8.0;

/// One training or validation input: the features and which of them the window has.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// `dim` values.
    pub values: Vec<f32>,
    /// `dim` flags.
    pub valid: Vec<bool>,
}

impl Input {
    /// The usable part of `f`.
    pub fn of(f: &ArrayFeatures) -> Self {
        Input {
            values: f.as_slice().to_vec(),
            valid: f.valid[..f.dim].to_vec(),
        }
    }
}

/// Per-feature centre and inverse standard deviation.
#[derive(Clone, Debug, PartialEq)]
pub struct Standardizer {
    /// Means.
    pub center: Vec<f32>,
    /// `1 / std` (1 for a constant feature).
    pub inv_scale: Vec<f32>,
}

impl Standardizer {
    /// Mean and standard deviation of each feature over the inputs that have it.
    pub fn fit(inputs: &[Input], dim: usize) -> Self {
        let mut center = vec![0.0f32; dim];
        let mut inv_scale = vec![1.0f32; dim];
        for j in 0..dim {
            let col: Vec<f64> = inputs
                .iter()
                .filter(|i| i.valid.get(j) == Some(&true))
                .filter_map(|i| i.values.get(j).map(|&x| f64::from(x)))
                .filter(|x| x.is_finite())
                .collect();
            let n = col.len().max(1) as f64;
            let mean = col.iter().sum::<f64>() / n;
            let var = col.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
            center[j] = mean as f32;
            if var.sqrt() > 1e-12 {
                inv_scale[j] = (1.0 / var.sqrt()) as f32;
            }
        }
        Standardizer { center, inv_scale }
    }

    /// The model's inputs of `input` (0 for a missing feature), the way
    /// `classifier_core::array::model` computes them in f32.
    pub fn apply(&self, input: &Input) -> Vec<f32> {
        self.center
            .iter()
            .zip(&self.inv_scale)
            .enumerate()
            .map(
                |(j, (&c, &s))| match (input.values.get(j), input.valid.get(j)) {
                    (Some(&x), Some(true)) if x.is_finite() => {
                        ((x - c) * s).clamp(-Z_LIMIT, Z_LIMIT)
                    }
                    _ => 0.0,
                },
            )
            .collect()
    }
}

/// A softmax regression (`hidden == 0`) or one-hidden-layer tanh network.
#[derive(Clone, Debug, PartialEq)]
pub struct Net {
    /// Inputs.
    pub dim: usize,
    /// Hidden units (0: none).
    pub hidden: usize,
    /// `[w1 (hidden x dim, row-major), b1 (hidden), w2 (CLASSES x width), b2 (CLASSES)]`,
    /// `width` = `hidden`, or `dim` without a hidden layer.
    pub params: Vec<f64>,
}

impl Net {
    fn width(&self) -> usize {
        if self.hidden == 0 {
            self.dim
        } else {
            self.hidden
        }
    }

    fn first_len(&self) -> usize {
        self.hidden * self.dim + self.hidden
    }

    /// Parameters.
    pub fn len(&self) -> usize {
        self.first_len() + CLASSES * self.width() + CLASSES
    }

    /// Always false (a network has its output layer).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Seeded Glorot-uniform weights, zero biases.
    pub fn new(dim: usize, hidden: usize, seed: u64) -> Self {
        let mut net = Net {
            dim,
            hidden,
            params: Vec::new(),
        };
        net.params = vec![0.0; net.len()];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let width = net.width();
        let first = net.first_len();
        let (w1, rest) = net.params.split_at_mut(first);
        let limit1 = (6.0 / (dim + hidden).max(1) as f64).sqrt();
        for w in w1.iter_mut().take(hidden * dim) {
            *w = rng.random_range(-limit1..limit1);
        }
        let limit2 = (6.0 / (width + CLASSES) as f64).sqrt();
        for w in rest.iter_mut().take(CLASSES * width) {
            *w = rng.random_range(-limit2..limit2);
        }
        net
    }

    /// The hidden layer's activations of `z` into `a` (`z` itself without a hidden layer).
    fn hidden_of(&self, z: &[f32], a: &mut Vec<f64>) {
        a.clear();
        if self.hidden == 0 {
            a.extend(z.iter().map(|&x| f64::from(x)));
            return;
        }
        let (w1, b1) = self.params.split_at(self.hidden * self.dim);
        for (row, b) in w1.chunks_exact(self.dim).zip(b1) {
            let s: f64 = row.iter().zip(z).map(|(w, &x)| w * f64::from(x)).sum();
            a.push((s + b).tanh());
        }
    }

    fn logits_of(&self, a: &[f64]) -> [f64; CLASSES] {
        let width = self.width();
        let out = &self.params[self.first_len()..];
        let (w2, b2) = out.split_at(CLASSES * width);
        let mut logits = [0.0; CLASSES];
        for ((l, row), b) in logits.iter_mut().zip(w2.chunks_exact(width)).zip(b2) {
            *l = row.iter().zip(a).map(|(w, x)| w * x).sum::<f64>() + b;
        }
        logits
    }

    /// Class probabilities of the standardized inputs `z`.
    pub fn probabilities(&self, z: &[f32]) -> [f64; CLASSES] {
        let mut a = Vec::with_capacity(self.width());
        self.hidden_of(z, &mut a);
        softmax(self.logits_of(&a))
    }

    /// Adds the cross-entropy gradient of one sample (`z`, label `y`) to `grad`; returns its
    /// loss.
    fn accumulate(&self, z: &[f32], y: usize, grad: &mut [f64], a: &mut Vec<f64>) -> f64 {
        self.hidden_of(z, a);
        let p = softmax(self.logits_of(a));
        let width = self.width();
        let first = self.first_len();
        let w2 = &self.params[first..first + CLASSES * width];
        let (g1, g_out) = grad.split_at_mut(first);
        let (gw2, gb2) = g_out.split_at_mut(CLASSES * width);
        let mut da = vec![0.0; width];
        for (k, ((&pk, gb), (grow, wrow))) in p
            .iter()
            .zip(gb2.iter_mut())
            .zip(gw2.chunks_exact_mut(width).zip(w2.chunks_exact(width)))
            .enumerate()
        {
            let d = pk - f64::from(u8::from(k == y));
            *gb += d;
            for ((g, &x), (w, da)) in grow.iter_mut().zip(a.iter()).zip(wrow.iter().zip(&mut da)) {
                *g += d * x;
                *da += d * w;
            }
        }
        if self.hidden > 0 {
            let (gw1, gb1) = g1.split_at_mut(self.hidden * self.dim);
            for ((grow, gb), (&ai, &dai)) in gw1
                .chunks_exact_mut(self.dim)
                .zip(gb1.iter_mut())
                .zip(a.iter().zip(&da))
            {
                let dpre = dai * (1.0 - ai * ai);
                *gb += dpre;
                for (g, &x) in grow.iter_mut().zip(z) {
                    *g += dpre * f64::from(x);
                }
            }
        }
        -p.get(y).copied().unwrap_or(0.0).max(1e-300).ln()
    }
}

fn softmax(logits: [f64; CLASSES]) -> [f64; CLASSES] {
    let m = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let e = logits.map(|l| (l - m).exp());
    let s: f64 = e.iter().sum();
    e.map(|x| x / s)
}

/// How to train.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrainConfig {
    /// Hidden units (0: softmax regression).
    pub hidden: usize,
    /// Passes over the training set.
    pub epochs: usize,
    /// Samples per Adam step.
    pub batch: usize,
    /// Adam's step at the start; it falls linearly to a tenth at the end.
    pub learning_rate: f64,
    /// Weight decay (on weights, not biases), per step, times the step size.
    pub weight_decay: f64,
    /// Seed of the initialization and of the shuffles.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            hidden: 48,
            epochs: 60,
            batch: 256,
            learning_rate: 3e-3,
            weight_decay: 1e-4,
            seed: 4_201,
        }
    }
}

/// Samples per gradient chunk: a batch's chunks run in parallel, their gradients are summed
/// in order (the same bits on any thread count).
const CHUNK: usize = 32;

/// Trains on standardized inputs `z` (`dim` per sample) with labels `y`; `epoch_done` is
/// called after each pass with the epoch and its mean loss.
pub fn train(
    z: &[Vec<f32>],
    y: &[usize],
    dim: usize,
    cfg: &TrainConfig,
    mut epoch_done: impl FnMut(usize, f64),
) -> Net {
    let mut net = Net::new(dim, cfg.hidden, cfg.seed);
    let n = net.len();
    let (mut m, mut v) = (vec![0.0f64; n], vec![0.0f64; n]);
    let (beta1, beta2, eps) = (0.9f64, 0.999f64, 1e-8);
    let mut order: Vec<usize> = (0..z.len().min(y.len())).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5eed);
    let decayed = weight_mask(&net);
    let mut step = 0i32;
    let steps_total = (cfg.epochs * order.len().div_ceil(cfg.batch.max(1))).max(1);
    for epoch in 0..cfg.epochs {
        order.shuffle(&mut rng);
        let mut loss = 0.0;
        for batch in order.chunks(cfg.batch.max(1)) {
            let parts: Vec<(Vec<f64>, f64)> = batch
                .par_chunks(CHUNK)
                .map(|chunk| {
                    let mut g = vec![0.0; n];
                    let mut a = Vec::new();
                    let l: f64 = chunk
                        .iter()
                        .map(|&i| net.accumulate(&z[i], y[i], &mut g, &mut a))
                        .sum();
                    (g, l)
                })
                .collect();
            let mut grad = vec![0.0; n];
            for (g, l) in &parts {
                loss += l;
                for (s, x) in grad.iter_mut().zip(g) {
                    *s += x;
                }
            }
            step += 1;
            let progress = f64::from(step - 1) / steps_total as f64;
            let lr = cfg.learning_rate * (1.0 - 0.9 * progress);
            let scale = 1.0 / batch.len() as f64;
            let (c1, c2) = (1.0 - beta1.powi(step), 1.0 - beta2.powi(step));
            for ((((p, g), m), v), &d) in net
                .params
                .iter_mut()
                .zip(&grad)
                .zip(&mut m)
                .zip(&mut v)
                .zip(&decayed)
            {
                let g = g * scale;
                *m = beta1 * *m + (1.0 - beta1) * g;
                *v = beta2 * *v + (1.0 - beta2) * g * g;
                *p -= lr * ((*m / c1) / ((*v / c2).sqrt() + eps));
                if d {
                    *p -= lr * cfg.weight_decay * *p;
                }
            }
        }
        epoch_done(epoch, loss / order.len().max(1) as f64);
    }
    net
}

/// Which parameters are weights (decayed) rather than biases.
fn weight_mask(net: &Net) -> Vec<bool> {
    let mut mask = vec![true; net.len()];
    let w1 = net.hidden * net.dim;
    for b in mask.iter_mut().skip(w1).take(net.hidden) {
        *b = false;
    }
    for b in mask.iter_mut().rev().take(CLASSES) {
        *b = false;
    }
    mask
}

/// The top label and its probability.
pub fn top(p: &[f64; CLASSES]) -> (usize, f64) {
    p.iter().copied().enumerate().fold(
        (0, f64::NEG_INFINITY),
        |b, (i, x)| if x > b.1 { (i, x) } else { b },
    )
}

/// The lowest confidence threshold whose answers (confidence >= threshold) are at least
/// `accuracy` right, and how many it answers, over `(confidence, right)` pairs; `None` when
/// no threshold reaches it.
pub fn calibrate_threshold(scored: &[(f64, bool)], accuracy: f64) -> Option<(f64, usize)> {
    let mut s: Vec<(f64, bool)> = scored.to_vec();
    s.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut right = 0usize;
    let mut best = None;
    for (i, &(c, ok)) in s.iter().enumerate() {
        right += usize::from(ok);
        let answered = i + 1;
        // A threshold between tied confidences cannot split them.
        let tied = s.get(i + 1).is_some_and(|n| n.0 == c);
        if !tied && right as f64 >= accuracy * answered as f64 {
            best = Some((c, answered));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic gradient of the loss agrees with central differences (the oracle).
    #[test]
    fn gradient_matches_finite_differences() {
        for hidden in [0usize, 4] {
            let net = Net::new(3, hidden, 7);
            let z = [0.3f32, -1.2, 0.7];
            let y = 2;
            let mut g = vec![0.0; net.len()];
            let loss = |n: &Net| -n.probabilities(&z)[y].ln();
            net.accumulate(&z, y, &mut g, &mut Vec::new());
            for (i, &gi) in g.iter().enumerate() {
                let (mut a, mut b) = (net.clone(), net.clone());
                a.params[i] += 1e-6;
                b.params[i] -= 1e-6;
                let fd = (loss(&a) - loss(&b)) / 2e-6;
                assert!((fd - gi).abs() < 1e-6, "param {i}: {fd} vs {gi}");
            }
        }
    }

    /// Two well-separated Gaussian classes are learned, the same bits twice.
    #[test]
    fn learns_a_separable_problem_deterministically() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut z = Vec::new();
        let mut y = Vec::new();
        for i in 0..400 {
            let c = i % 2;
            let shift = if c == 0 { -2.0 } else { 2.0 };
            z.push(vec![
                shift + rng.random_range(-1.0f32..1.0),
                rng.random_range(-1.0..1.0),
            ]);
            y.push(c);
        }
        let cfg = TrainConfig {
            hidden: 4,
            epochs: 20,
            batch: 64,
            ..TrainConfig::default()
        };
        let a = train(&z, &y, 2, &cfg, |_, _| {});
        let b = train(&z, &y, 2, &cfg, |_, _| {});
        assert_eq!(a, b);
        let right = z
            .iter()
            .zip(&y)
            .filter(|(z, y)| top(&a.probabilities(z)).0 == **y)
            .count();
        assert!(right >= 396, "{right} of 400");
    }

    #[test]
    fn threshold_keeps_the_most_answers_at_the_accuracy() {
        // 10 sure and right, then 1 wrong, then 9 right: 98% is reached by the first 10 only,
        // 90% by all 20 (18 of 20).
        let mut s: Vec<(f64, bool)> = (0..10).map(|i| (0.99 - 0.001 * i as f64, true)).collect();
        s.push((0.9, false));
        s.extend((0..9).map(|i| (0.8 - 0.01 * i as f64, true)));
        assert_eq!(calibrate_threshold(&s, 0.98).map(|t| t.1), Some(10));
        assert_eq!(calibrate_threshold(&s, 0.90).map(|t| t.1), Some(20));
        assert_eq!(calibrate_threshold(&[(0.5, false)], 0.98), None);
    }
}

impl Net {
    /// The library's model section ([`classifier_core::array::model`]): `s`'s centres and
    /// inverse scales, then the parameters, in f32.
    pub fn section(&self, s: &Standardizer) -> Vec<f32> {
        s.center
            .iter()
            .chain(&s.inv_scale)
            .copied()
            .chain(self.params.iter().map(|&p| p as f32))
            .collect()
    }
}

/// Where the model's training draws come from and how it is trained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelConfig {
    /// Training draws per label (each also with one channel dead).
    pub per_regime: usize,
    /// Their seed.
    pub seed: u64,
    /// The training.
    pub train: TrainConfig,
}

/// The standardized inputs and labels of draws' features, as read and with a channel dead
/// (a draw without features adds nothing), and the standardizer fitted on the draws as read.
pub fn training_set(
    drawn: &[super::wakes::DrawFeatures],
    dim: usize,
) -> (Standardizer, Vec<Vec<f32>>, Vec<usize>) {
    let clean: Vec<Input> = drawn
        .iter()
        .filter_map(|d| d.features.as_ref().ok().map(Input::of))
        .collect();
    let s = Standardizer::fit(&clean, dim);
    let (mut z, mut y) = (Vec::new(), Vec::new());
    for d in drawn {
        for f in [&d.features, &d.dead].into_iter().flatten() {
            z.push(s.apply(&Input::of(f)));
            y.push(d.target.label as usize);
        }
    }
    (s, z, y)
}
