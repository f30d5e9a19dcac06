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
const _: () = assert!(LANES == 16, "block_avx2 computes two vectors of 8");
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
    #[inline(always)]
    fn apply(self, x: f32) -> f32 {
        match self {
            Activation::Identity => x,
            // NaN stays NaN: a broken observation is reported, not hidden
            Activation::Elu => {
                let below = exp_m1_nonpositive(x.min(0.0));
                if x > 0.0 || x.is_nan() { x } else { below }
            }
            Activation::Relu if x < 0.0 => 0.0,
            Activation::Relu => x,
        }
    }

    /// Over a whole layer's outputs (a loop the compiler vectorises: the
    /// policies' ELU was most of a forward pass through libm's expm1f).
    #[inline(always)]
    fn apply_all(self, values: &mut [f32]) {
        if self != Activation::Identity {
            values.iter_mut().for_each(|v| *v = self.apply(*v));
        }
    }
}

/// exp(x) - 1 for x <= 0 (the ELU's negative side) from additions and
/// multiplications alone, branch-free, so that it vectorises and gives the
/// same bits everywhere: x = k ln 2 + r with |r| <= ln 2 / 2, expm1(r) by
/// its Taylor series to r^7 (error under 1e-8), then 2^k (expm1(r) + 1) - 1
/// as 2^k expm1(r) + (2^k - 1), exact for k = 0 (small x keep their precision).
/// Within 2 ulps of the true value (a test checks it against libm).
#[inline(always)]
fn exp_m1_nonpositive(x: f32) -> f32 {
    const LN2_HI: f32 = 0.693_145_75;
    const LN2_LO: f32 = 1.428_606_8e-6;
    // 1.5 * 2^23: adding and taking it away rounds to the nearest whole
    // number with two additions (ceil or round would be a libm call on SSE2)
    const ROUND: f32 = 12_582_912.0;
    let x = x.max(-87.0);
    let k = (x * std::f32::consts::LOG2_E + ROUND) - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let p = r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    // 2^k from the bits of ROUND + k + 127, whose low bits are k + 127 (from 1 to 127)
    let scale = f32::from_bits((k + (ROUND + 127.0)).to_bits() << 23);
    scale * p + (scale - 1.0)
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
    }
}

/// y = b + W x for every row, in the fixed order; the fastest kernel the
/// processor runs, all of which give the same bits.
fn affine(layer: &Dense, x: &[f32], stride: usize, rows: usize, y: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: the processor has AVX2, which is all `affine_avx2` is compiled to use.
        return unsafe { affine_avx2(layer, x, stride, rows, y) };
    }
    affine_kernel(layer, x, stride, rows, y)
}

/// The processor has AVX2 and `SUMO_GAIL_NO_AVX2` is not set (with it set,
/// a run computes as on a processor without AVX2: the same bits, slower;
/// how the golden digests are checked for such processors).
#[cfg(target_arch = "x86_64")]
fn use_avx2() -> bool {
    static AVX2: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVX2.get_or_init(|| std::is_x86_feature_detected!("avx2") && std::env::var_os("SUMO_GAIL_NO_AVX2").is_none())
}

/// The kernel with its full row blocks in AVX2 intrinsics (compiled from
/// the plain loops, the compiler folded each weight load into every row's
/// multiply, and the loads were the bottleneck): the same operations in
/// the same order as `block`, so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn affine_avx2(layer: &Dense, x: &[f32], stride: usize, rows: usize, y: &mut [f32]) {
    for c0 in (0..layer.width).step_by(LANES) {
        let mut r = 0;
        while r + ROWS <= rows {
            block_avx2(layer, x, stride, r, c0, y);
            r += ROWS;
        }
        while r < rows {
            block::<1>(layer, x, stride, r, c0, y);
            r += 1;
        }
    }
    layer.activation.apply_all(y);
}

/// `block::<ROWS>` with the weights of an input loaded once for all rows.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn block_avx2(layer: &Dense, x: &[f32], stride: usize, r0: usize, c0: usize, y: &mut [f32]) {
    use std::arch::x86_64::*;
    let (width, inputs) = (layer.width, layer.inputs);
    assert!(c0 + LANES <= width && x.len() >= (r0 + ROWS - 1) * stride + inputs && y.len() >= (r0 + ROWS) * width, "a block inside the layer");
    // SAFETY: every pointer below stays inside the slices checked just above
    // (weights: inputs x width, bias: width, x rows r0.. r0 + ROWS - 1, y likewise).
    unsafe {
        let bias = layer.bias.as_ptr().add(c0);
        let mut acc = [[_mm256_loadu_ps(bias), _mm256_loadu_ps(bias.add(8))]; ROWS];
        let rows: [*const f32; ROWS] = std::array::from_fn(|r| x.as_ptr().add((r0 + r) * stride));
        let weights = layer.weights.as_ptr().add(c0);
        for i in 0..inputs {
            let w = [_mm256_loadu_ps(weights.add(i * width)), _mm256_loadu_ps(weights.add(i * width + 8))];
            for (row, from) in acc.iter_mut().zip(&rows) {
                let xv = _mm256_set1_ps(*from.add(i));
                row[0] = _mm256_add_ps(row[0], _mm256_mul_ps(xv, w[0]));
                row[1] = _mm256_add_ps(row[1], _mm256_mul_ps(xv, w[1]));
            }
        }
        for (r, row) in acc.iter().enumerate() {
            let out = y.as_mut_ptr().add((r0 + r) * width + c0);
            _mm256_storeu_ps(out, row[0]);
            _mm256_storeu_ps(out.add(8), row[1]);
        }
    }
}

#[inline(always)]
fn affine_kernel(layer: &Dense, x: &[f32], stride: usize, rows: usize, y: &mut [f32]) {
    // a panel of LANES outputs' weights at a time, kept in cache for every row
    for c0 in (0..layer.width).step_by(LANES) {
        let mut r = 0;
        while r + ROWS <= rows {
            block::<ROWS>(layer, x, stride, r, c0, y);
            r += ROWS;
        }
        while r < rows {
            block::<1>(layer, x, stride, r, c0, y);
            r += 1;
        }
    }
    layer.activation.apply_all(y);
}

/// R rows from row `r0`, the `LANES` outputs from `c0`.
#[inline(always)]
fn block<const R: usize>(layer: &Dense, x: &[f32], stride: usize, r0: usize, c0: usize, y: &mut [f32]) {
    let width = layer.width;
    {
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

/// A model's weights by name (libtorch's names), each flat with its shape.
pub type Weights = std::collections::HashMap<String, (Vec<f32>, Vec<i64>)>;

/// Every variable of a libtorch var store, by name: what a network here is built from.
pub fn weights_of(vs: &tch::nn::VarStore) -> Weights {
    vs.variables().into_iter().map(|(name, t)| (name, (Vec::<f32>::from(&t.to_kind(tch::Kind::Float).flatten(0, -1)), t.size()))).collect()
}

/// Observations z-scored as the models read them, in f32 as libtorch computes
/// it: ((obs - mean) / std), clipped to the policies' `NORMALIZATION_CLIP` sigmas.
pub fn normalised<'a>(obs: &'a [f32], mean: &'a [f32], std: &'a [f32]) -> impl Iterator<Item = f32> + 'a {
    let clip = super::NORMALIZATION_CLIP;
    obs.iter().zip(mean.iter().zip(std)).map(move |(o, (m, s))| ((o - m) / s).clamp(-clip, clip))
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + math::exp(-x))
}

/// A recurrent cell's gate pre-activations: W_ih x + b_ih and W_hh h + b_hh,
/// `gates` blocks of `units` each (libtorch's layout, which GRU and LSTM share).
#[derive(Debug, Clone, PartialEq)]
struct Gates {
    units: usize,
    input: Dense,
    hidden: Dense,
}

impl Gates {
    /// From libtorch's weight_ih [gates u][inputs], weight_hh [gates u][u], bias_ih, bias_hh [gates u].
    fn new(weight_ih: &[f32], weight_hh: &[f32], bias_ih: &[f32], bias_hh: &[f32], inputs: usize, gates: usize) -> Gates {
        let units = bias_ih.len() / gates;
        Gates { units, input: Dense::new(weight_ih, bias_ih, inputs, Activation::Identity), hidden: Dense::new(weight_hh, bias_hh, units, Activation::Identity) }
    }

    /// Both pre-activations of `rows` rows into `scratch` (a: the input's,
    /// b: the state's); gate n of row r, unit k at `a[r * wa + n * units + k]`
    /// with the returned row widths (wa, wb).
    fn compute(&self, x: &[f32], stride: usize, rows: usize, h: &[f32], scratch: &mut Scratch) -> (usize, usize) {
        self.input.forward(x, stride, rows, &mut scratch.a);
        self.hidden.forward(h, self.units, rows, &mut scratch.b);
        (self.input.width, self.hidden.width)
    }
}

/// A GRU cell (libtorch's equations and gate order: reset, update, new).
#[derive(Debug, Clone, PartialEq)]
pub struct Gru(Gates);

impl Gru {
    /// From libtorch's weight_ih [3u][inputs], weight_hh [3u][u], bias_ih, bias_hh [3u].
    pub fn new(weight_ih: &[f32], weight_hh: &[f32], bias_ih: &[f32], bias_hh: &[f32], inputs: usize) -> Gru {
        Gru(Gates::new(weight_ih, weight_hh, bias_ih, bias_hh, inputs, 3))
    }

    pub fn units(&self) -> usize {
        self.0.units
    }

    /// One step of `rows` agents: inputs `x` (row stride `stride`), states
    /// `h` [rows][units], updated in place.
    pub fn step(&self, x: &[f32], stride: usize, rows: usize, h: &mut [f32], scratch: &mut Scratch) {
        let u = self.0.units;
        let (wi, wh) = self.0.compute(x, stride, rows, h, scratch);
        let (gi, gh) = (&scratch.a, &scratch.b);
        for r in 0..rows {
            for k in 0..u {
                let (i, j) = (r * wi + k, r * wh + k);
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
pub struct Lstm(Gates);

impl Lstm {
    /// From libtorch's weight_ih [4u][inputs], weight_hh [4u][u], bias_ih, bias_hh [4u].
    pub fn new(weight_ih: &[f32], weight_hh: &[f32], bias_ih: &[f32], bias_hh: &[f32], inputs: usize) -> Lstm {
        Lstm(Gates::new(weight_ih, weight_hh, bias_ih, bias_hh, inputs, 4))
    }

    pub fn units(&self) -> usize {
        self.0.units
    }

    /// One step of `rows` sequences: inputs `x` (row stride `stride`), hidden
    /// states `h` and cells `c` [rows][units], updated in place.
    pub fn step(&self, x: &[f32], stride: usize, rows: usize, h: &mut [f32], c: &mut [f32], scratch: &mut Scratch) {
        let u = self.0.units;
        let (wi, wh) = self.0.compute(x, stride, rows, h, scratch);
        let (gi, gh) = (&scratch.a, &scratch.b);
        for r in 0..rows {
            for k in 0..u {
                let (i, j) = (r * wi + k, r * wh + k);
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
            // with the ELU too: both kernels give the same bits
            let elu = Dense::new(&w, &b, inputs, Activation::Elu);
            let (mut portable_elu, mut dispatched_elu) = (vec![0.0; rows * elu.width()], Vec::new());
            affine_kernel(&elu, &x, inputs, rows, &mut portable_elu);
            elu.forward(&x, inputs, rows, &mut dispatched_elu);
            assert!(portable_elu.iter().zip(&dispatched_elu).all(|(p, d)| p.to_bits() == d.to_bits()), "{inputs}x{outputs}: the ELU's bits");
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
        for i in 0..200_000 {
            let x = -(i as f32) * 1e-4 - if i % 2 == 0 { 0.0 } else { 1e-7 * i as f32 };
            let (ours, libm) = (Activation::Elu.apply(x), math::exp_m1(x));
            assert!((ours - libm).abs() <= 2.0 * f32::EPSILON * libm.abs().max(f32::MIN_POSITIVE), "{x}: {ours} against libm's {libm}");
        }
        assert_eq!(Activation::Elu.apply(-200.0), -1.0);
        assert_eq!(Activation::Elu.apply(0.0), 0.0);
        assert_eq!(Activation::Relu.apply(-3.0), 0.0);
        assert!(Activation::Relu.apply(f32::NAN).is_nan() && Activation::Elu.apply(f32::NAN).is_nan());
    }
}
