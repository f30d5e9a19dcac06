//! Inference in plain Rust: the forward pass of every learned driver that
//! `run`, `eval` and `sweep` use, giving the same bits on every x86-64
//! machine. libtorch picks its kernels by processor (OpenBLAS's per-CPU
//! GEMMs, its own AVX2 / AVX-512 paths), and they sum in different orders: a
//! closed-loop traffic run amplifies that last bit into other collisions.
//! Here every output of a layer is summed in one fixed order (the bias, then
//! the inputs' products in input order), each product and sum rounded on its
//! own (Rust never fuses them into FMAs), and the nonlinearities come from
//! [`crate::math`]. The kernel is compiled twice, for SSE2 (every x86-64) and
//! for AVX2 (picked at run time): the lanes only change how many outputs are
//! computed at once, never an output's order of operations, so both give the
//! same bits (a test checks it against the plain triple loop). libtorch
//! stays for training.

use crate::math;

/// Outputs computed together: a multiple of every vector width used.
const LANES: usize = 16;
/// Rows (agents) computed together, sharing each weight load.
const ROWS: usize = 4;

/// What follows a layer's affine map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    Identity,
    /// x for x > 0, else exp(x) - 1 (the policies').
    Elu,
    /// max(x, 0) (the VAE decoder's and the posterior's).
    Relu,
}

impl Activation {
    fn apply(self, x: f32) -> f32 {
        match self {
            Activation::Identity => x,
            Activation::Elu if x > 0.0 => x,
            Activation::Elu => math::exp_m1(x),
            // NaN stays NaN: a broken observation is reported, not hidden
            Activation::Relu if x < 0.0 => 0.0,
            Activation::Relu => x,
        }
    }
}

/// A fully connected layer: y = activation(b + W x).
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    inputs: usize,
    outputs: usize,
    /// `outputs` rounded up to a multiple of `LANES`.
    width: usize,
    /// Input-major [inputs][width] (the transpose of libtorch's [outputs][inputs]),
    /// zero past `outputs`.
    weights: Vec<f32>,
    bias: Vec<f32>,
    activation: Activation,
}

impl Dense {
    /// From libtorch's layout: `weight` [outputs][inputs] row-major, `bias` [outputs].
    pub fn new(weight: &[f32], bias: &[f32], inputs: usize, activation: Activation) -> Dense {
        let outputs = bias.len();
        assert_eq!(weight.len(), outputs * inputs, "a weight of {outputs} x {inputs}");
        let width = outputs.div_ceil(LANES) * LANES;
        let mut weights = vec![0.0; inputs * width];
        for (o, row) in weight.chunks_exact(inputs).enumerate() {
            for (i, w) in row.iter().enumerate() {
                weights[i * width + o] = *w;
            }
        }
        let mut padded = bias.to_vec();
        padded.resize(width, 0.0);
        Dense { inputs, outputs, width, weights, bias: padded, activation }
    }

    pub fn inputs(&self) -> usize {
        self.inputs
    }

    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The row stride of what `forward` writes.
    pub fn width(&self) -> usize {
        self.width
    }

    /// `rows` rows of `inputs` values (row r at `x[r * stride..]`) into `y`,
    /// `rows` x `width()` (columns past `outputs()` are padding).
    pub fn forward(&self, x: &[f32], stride: usize, rows: usize, y: &mut Vec<f32>) {
        assert!(stride >= self.inputs && (rows == 0 || x.len() >= (rows - 1) * stride + self.inputs), "{rows} rows of {} inputs", self.inputs);
        y.clear();
        y.resize(rows * self.width, 0.0);
        affine(self, x, stride, rows, y);
        if self.activation != Activation::Identity {
            y.iter_mut().for_each(|v| *v = self.activation.apply(*v));
        }
    }
}

/// y = b + W x for every row, in the fixed order; the fastest kernel the
/// processor runs, all of which give the same bits.
fn affine(layer: &Dense, x: &[f32], stride: usize, rows: usize, y: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, which is all `affine_avx2` is compiled to use.
        return unsafe { affine_avx2(layer, x, stride, rows, y) };
    }
    affine_kernel(layer, x, stride, rows, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn affine_avx2(layer: &Dense, x: &[f32], stride: usize, rows: usize, y: &mut [f32]) {
    affine_kernel(layer, x, stride, rows, y)
}

#[inline(always)]
fn affine_kernel(layer: &Dense, x: &[f32], stride: usize, rows: usize, y: &mut [f32]) {
    let mut r = 0;
    while r + ROWS <= rows {
        block::<ROWS>(layer, x, stride, r, y);
        r += ROWS;
    }
    while r < rows {
        block::<1>(layer, x, stride, r, y);
        r += 1;
    }
}

/// R rows from row `r0`, `LANES` outputs at a time.
#[inline(always)]
fn block<const R: usize>(layer: &Dense, x: &[f32], stride: usize, r0: usize, y: &mut [f32]) {
    let width = layer.width;
    for c0 in (0..width).step_by(LANES) {
        let mut acc = [[0.0f32; LANES]; R];
        for row in acc.iter_mut() {
            row.copy_from_slice(&layer.bias[c0..c0 + LANES]);
        }
        for i in 0..layer.inputs {
            let w: &[f32; LANES] = layer.weights[i * width + c0..][..LANES].try_into().expect("a lane block");
            for (r, row) in acc.iter_mut().enumerate() {
                let xv = x[(r0 + r) * stride + i];
                for c in 0..LANES {
                    row[c] += xv * w[c];
                }
            }
        }
        for (r, row) in acc.iter().enumerate() {
            y[(r0 + r) * width + c0..][..LANES].copy_from_slice(row);
        }
    }
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + math::exp(-x))
}

/// A GRU cell (libtorch's equations and gate order: reset, update, new).
#[derive(Debug, Clone, PartialEq)]
pub struct Gru {
    units: usize,
    input: Dense,
    hidden: Dense,
}

impl Gru {
    /// From libtorch's weight_ih [3u][inputs], weight_hh [3u][u], bias_ih, bias_hh [3u].
    pub fn new(weight_ih: &[f32], weight_hh: &[f32], bias_ih: &[f32], bias_hh: &[f32], inputs: usize) -> Gru {
        let units = bias_ih.len() / 3;
        Gru { units, input: Dense::new(weight_ih, bias_ih, inputs, Activation::Identity), hidden: Dense::new(weight_hh, bias_hh, units, Activation::Identity) }
    }

    pub fn units(&self) -> usize {
        self.units
    }

    /// One step of `rows` agents: inputs `x` (row stride `stride`), states
    /// `h` [rows][units], updated in place.
    pub fn step(&self, x: &[f32], stride: usize, rows: usize, h: &mut [f32], scratch: &mut Scratch) {
        let u = self.units;
        self.input.forward(x, stride, rows, &mut scratch.a);
        self.hidden.forward(h, u, rows, &mut scratch.b);
        let (gi, gh, w) = (&scratch.a, &scratch.b, self.input.width);
        for r in 0..rows {
            for k in 0..u {
                let (i, j) = (r * w + k, r * self.hidden.width + k);
                let reset = sigmoid(gi[i] + gh[j]);
                let update = sigmoid(gi[i + u] + gh[j + u]);
                let new = math::tanh(gi[i + 2 * u] + reset * gh[j + 2 * u]);
                let old = &mut h[r * u + k];
                *old = (1.0 - update) * new + update * *old;
            }
        }
    }
}

/// An LSTM cell (libtorch's equations and gate order: input, forget, cell, output).
#[derive(Debug, Clone, PartialEq)]
pub struct Lstm {
    units: usize,
    input: Dense,
    hidden: Dense,
}

impl Lstm {
    /// From libtorch's weight_ih [4u][inputs], weight_hh [4u][u], bias_ih, bias_hh [4u].
    pub fn new(weight_ih: &[f32], weight_hh: &[f32], bias_ih: &[f32], bias_hh: &[f32], inputs: usize) -> Lstm {
        let units = bias_ih.len() / 4;
        Lstm { units, input: Dense::new(weight_ih, bias_ih, inputs, Activation::Identity), hidden: Dense::new(weight_hh, bias_hh, units, Activation::Identity) }
    }

    pub fn units(&self) -> usize {
        self.units
    }

    /// One step of `rows` sequences: inputs `x` (row stride `stride`), hidden
    /// states `h` and cells `c` [rows][units], updated in place.
    pub fn step(&self, x: &[f32], stride: usize, rows: usize, h: &mut [f32], c: &mut [f32], scratch: &mut Scratch) {
        let u = self.units;
        self.input.forward(x, stride, rows, &mut scratch.a);
        self.hidden.forward(h, u, rows, &mut scratch.b);
        let (gi, gh, w) = (&scratch.a, &scratch.b, self.input.width);
        for r in 0..rows {
            for k in 0..u {
                let (i, j) = (r * w + k, r * self.hidden.width + k);
                let gate = |n: usize| gi[i + n * u] + gh[j + n * u];
                let cell = sigmoid(gate(1)) * c[r * u + k] + sigmoid(gate(0)) * math::tanh(gate(2));
                c[r * u + k] = cell;
                h[r * u + k] = sigmoid(gate(3)) * math::tanh(cell);
            }
        }
    }
}

/// Buffers a forward pass reuses from call to call.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    a: Vec<f32>,
    b: Vec<f32>,
}

/// Feed-forward layers applied in turn: `rows` rows of `x` (stride
/// `stride`) to the last layer's outputs, returned with their row stride.
pub fn feed_forward<'s>(layers: &[Dense], x: &[f32], stride: usize, rows: usize, scratch: &'s mut Scratch) -> (&'s [f32], usize) {
    let Scratch { a, b } = scratch;
    let (mut from, mut into) = (a, b);
    from.clear();
    from.extend_from_slice(&x[..if rows == 0 { 0 } else { (rows - 1) * stride + layers.first().map_or(stride, |l| l.inputs) }]);
    let mut width = stride;
    for layer in layers {
        layer.forward(from, width, rows, into);
        width = layer.width;
        std::mem::swap(&mut from, &mut into);
    }
    (from.as_slice(), width)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random(n: usize, rng: &mut rand_chacha::ChaCha8Rng) -> Vec<f32> {
        (0..n).map(|_| rng.gen_range(-1.0f32..1.0)).collect()
    }

    /// The plain triple loop in the order the module promises.
    fn reference(weight: &[f32], bias: &[f32], inputs: usize, x: &[f32], rows: usize) -> Vec<f32> {
        let outputs = bias.len();
        let mut y = Vec::new();
        for r in 0..rows {
            for o in 0..outputs {
                let mut acc = bias[o];
                for i in 0..inputs {
                    acc += x[r * inputs + i] * weight[o * inputs + i];
                }
                y.push(acc);
            }
        }
        y
    }

    #[test]
    fn every_kernel_gives_the_plain_loops_bits_for_any_shape() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for &(inputs, outputs, rows) in &[(66, 256, 1), (66, 256, 7), (256, 128, 100), (3, 2, 5), (64, 192, 13), (1, 17, 4)] {
            let (w, b, x) = (random(inputs * outputs, &mut rng), random(outputs, &mut rng), random(inputs * rows, &mut rng));
            let layer = Dense::new(&w, &b, inputs, Activation::Identity);
            let want = reference(&w, &b, inputs, &x, rows);
            let mut portable = vec![0.0; rows * layer.width()];
            affine_kernel(&layer, &x, inputs, rows, &mut portable);
            let mut dispatched = Vec::new();
            layer.forward(&x, inputs, rows, &mut dispatched);
            for r in 0..rows {
                for o in 0..outputs {
                    let (p, d, e) = (portable[r * layer.width() + o], dispatched[r * layer.width() + o], want[r * outputs + o]);
                    assert!(p.to_bits() == e.to_bits() && d.to_bits() == e.to_bits(), "{inputs}x{outputs}, row {r}, output {o}: {p} {d} {e}");
                }
            }
        }
    }

    #[test]
    fn activations_follow_their_definitions() {
        assert_eq!(Activation::Elu.apply(2.0), 2.0);
        assert!((Activation::Elu.apply(-1.0) - (math::exp(-1.0f32) - 1.0)).abs() < 1e-7);
        assert_eq!(Activation::Relu.apply(-3.0), 0.0);
        assert!(Activation::Relu.apply(f32::NAN).is_nan() && Activation::Elu.apply(f32::NAN).is_nan());
    }
}
