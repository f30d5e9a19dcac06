//! Trust Region Policy Optimization, the policy step of GAIL / PS-GAIL:
//! maximise the importance-weighted advantage subject to a mean KL bound,
//! by conjugate gradient on Fisher-vector products (double backward of the
//! KL) and a backtracking line search that checks the bound and the
//! improvement.
use tch::{Kind, Tensor};

/// TRPO's numbers (defaults of the reference code).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
// a section given in part takes the rest from the defaults
#[serde(default, deny_unknown_fields)]
pub struct TrpoConfig {
    pub max_kl: f64,
    pub cg_iterations: usize,
    pub cg_damping: f64,
    pub backtrack_ratio: f64,
    pub max_backtracks: usize,
    /// The share of the batch (samples, or whole sequences for a recurrent policy)
    /// on which the Fisher-vector products of the conjugate gradient are computed;
    /// the line search checks the KL bound on the whole batch.
    #[serde(default = "whole_batch")]
    pub fvp_subsample: f64,
}

fn whole_batch() -> f64 {
    1.0
}

impl Default for TrpoConfig {
    fn default() -> Self {
        TrpoConfig { max_kl: 0.01, cg_iterations: 10, cg_damping: 0.1, backtrack_ratio: 0.8, max_backtracks: 15, fvp_subsample: 1.0 }
    }
}

/// What a step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrpoStep {
    pub surrogate_before: f64,
    pub surrogate_after: f64,
    /// Mean KL between the old and the new policy, as measured after the step.
    pub kl: f64,
    /// Fraction of the full step taken (0: rejected, parameters unchanged).
    pub step_fraction: f64,
    /// Seconds in the gradient and conjugate gradient, and in the line search.
    pub cg_seconds: f64,
    pub search_seconds: f64,
}

/// The parameters as one flat vector, and back.
pub fn flatten(params: &[Tensor]) -> Tensor {
    Tensor::cat(&params.iter().map(|p| p.detach().flatten(0, -1)).collect::<Vec<_>>(), 0)
}

pub fn assign(params: &[Tensor], flat: &Tensor) {
    tch::no_grad(|| {
        let mut at = 0;
        for p in params {
            let n = p.numel() as i64;
            let mut p = p.shallow_clone();
            p.copy_(&flat.narrow(0, at, n).view_as(&p));
            at += n;
        }
    });
}

/// Gradient of `y` with respect to `params`, flattened (optionally keeping the
/// graph so that it can be differentiated again).
pub fn flat_grad(y: &Tensor, params: &[Tensor], create_graph: bool) -> Tensor {
    let grads = Tensor::run_backward(&[y], params, true, create_graph);
    Tensor::cat(&grads.iter().map(|g| g.flatten(0, -1)).collect::<Vec<_>>(), 0)
}

/// F v for the Fisher matrix F of the mean KL (the Hessian of `kl` at the
/// current parameters), by double backward, plus damping * v.
pub fn fisher_vector_product(kl: &dyn Fn() -> Tensor, params: &[Tensor], v: &Tensor, damping: f64) -> Tensor {
    let g = flat_grad(&kl(), params, true);
    let gv = (&g * v).sum(Kind::Float);
    flat_grad(&gv, params, false).detach() + damping * v
}

/// Solves F x = b by conjugate gradient.
pub fn conjugate_gradient(fvp: &dyn Fn(&Tensor) -> Tensor, b: &Tensor, iterations: usize) -> Tensor {
    let mut x = b.zeros_like();
    let mut r = b.copy();
    let mut p = b.copy();
    let mut rr = r.dot(&r).double_value(&[]);
    for _ in 0..iterations {
        if rr < 1e-10 {
            break;
        }
        let fp = fvp(&p);
        let alpha = rr / p.dot(&fp).double_value(&[]).max(1e-12);
        x += &p * alpha;
        r -= &fp * alpha;
        let next = r.dot(&r).double_value(&[]);
        p = &r + &p * (next / rr);
        rr = next;
    }
    x
}

/// One TRPO step on `params`. `surrogate()` is the objective to maximise
/// (importance-weighted advantage) and `kl()` the mean KL from the policy the
/// data came from, both evaluated at the current parameters.
/// `fvp_kl` is the KL the Fisher-vector products differentiate (the whole
/// batch's, or a subsample's); `kl`, the whole batch's, bounds the step.
pub fn step(params: &[Tensor], surrogate: &dyn Fn() -> Tensor, kl: &dyn Fn() -> Tensor, fvp_kl: &dyn Fn() -> Tensor, config: &TrpoConfig) -> TrpoStep {
    let started = std::time::Instant::now();
    let before = surrogate();
    let surrogate_before = before.double_value(&[]);
    let g = flat_grad(&before, params, false).detach();
    let fvp = |v: &Tensor| fisher_vector_product(fvp_kl, params, v, config.cg_damping);
    let direction = conjugate_gradient(&fvp, &g, config.cg_iterations);
    let shs = 0.5 * direction.dot(&fvp(&direction)).double_value(&[]);
    let old = flatten(params);
    let cg_seconds = started.elapsed().as_secs_f64();
    let rejected = |search: std::time::Instant| TrpoStep { surrogate_before, surrogate_after: surrogate_before, kl: 0.0, step_fraction: 0.0, cg_seconds, search_seconds: search.elapsed().as_secs_f64() };
    let search = std::time::Instant::now();
    if !(shs > 0.0) {
        return rejected(search);
    }
    let full = &direction * (config.max_kl / shs).sqrt();
    let mut fraction = 1.0;
    for _ in 0..config.max_backtracks {
        assign(params, &(&old + &full * fraction));
        let (after, measured_kl) = tch::no_grad(|| (surrogate().double_value(&[]), kl().double_value(&[])));
        if measured_kl <= config.max_kl && after > surrogate_before {
            return TrpoStep { surrogate_before, surrogate_after: after, kl: measured_kl, step_fraction: fraction, cg_seconds, search_seconds: search.elapsed().as_secs_f64() };
        }
        fraction *= config.backtrack_ratio;
    }
    assign(params, &old);
    rejected(search)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-parameter Gaussian "policy" N(theta, 1) per dimension.
    fn kl_to(old: &Tensor, theta: &Tensor) -> Tensor {
        // KL(N(old, 1) || N(theta, 1)) = |theta - old|^2 / 2
        0.5 * (theta - old).square().sum(Kind::Float)
    }

    #[test]
    fn fisher_vector_product_matches_finite_differences() {
        // a non-quadratic KL-like function: the Hessian depends on theta
        let theta = Tensor::of_slice(&[0.3f64, -0.2, 0.5]).set_requires_grad(true);
        let f = || (theta.exp() * Tensor::of_slice(&[1.0f64, 2.0, 0.5])).sum(Kind::Double) + theta.prod(Kind::Double);
        let v = Tensor::of_slice(&[0.7f64, -0.1, 0.4]);
        let fvp = fisher_vector_product(&f, &[theta.shallow_clone()], &v, 0.0);
        // central difference of the gradient along v
        let eps = 1e-5;
        let grad_at = |t: &Tensor| {
            let t = t.detach().set_requires_grad(true);
            let y = (t.exp() * Tensor::of_slice(&[1.0f64, 2.0, 0.5])).sum(Kind::Double) + t.prod(Kind::Double);
            flat_grad(&y, &[t.shallow_clone()], false)
        };
        let fd = (grad_at(&(theta.detach() + &v * eps)) - grad_at(&(theta.detach() - &v * eps))) / (2.0 * eps);
        let diff = (fvp - fd).abs().max().double_value(&[]);
        assert!(diff < 1e-6, "{diff}");
    }

    #[test]
    fn conjugate_gradient_solves_a_linear_system() {
        let a = Tensor::of_slice(&[4.0f64, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0]).view([3, 3]);
        let b = Tensor::of_slice(&[1.0f64, 2.0, 3.0]);
        let x = conjugate_gradient(&|v: &Tensor| a.mv(v), &b, 10);
        let residual = (a.mv(&x) - &b).abs().max().double_value(&[]);
        assert!(residual < 1e-8, "{residual}");
    }

    #[test]
    fn a_step_improves_the_objective_within_the_kl_bound() {
        // maximise -(theta - target)^2 from theta = 0: the KL bound limits the step
        let theta = Tensor::zeros(&[2], (Kind::Double, tch::Device::Cpu)).set_requires_grad(true);
        let old = theta.detach().copy();
        let target = Tensor::of_slice(&[3.0f64, -1.0]);
        let surrogate = || -(&theta - &target).square().sum(Kind::Double);
        let kl = || kl_to(&old, &theta);
        let config = TrpoConfig { max_kl: 0.01, ..TrpoConfig::default() };
        let s = step(&[theta.shallow_clone()], &surrogate, &kl, &kl, &config);
        assert!(s.surrogate_after > s.surrogate_before, "{s:?}");
        assert!(s.kl <= 0.01 + 1e-12 && s.kl > 0.005, "{s:?}");
        // the step points at the target: theta is parallel to it
        let t = Vec::<f64>::from(&theta.detach());
        assert!((t[0] / t[1] + 3.0).abs() < 1e-6, "{t:?}");
        // many steps get there, each within the bound
        for _ in 0..400 {
            let old = theta.detach().copy();
            let kl = || kl_to(&old, &theta);
            let s = step(&[theta.shallow_clone()], &surrogate, &kl, &kl, &config);
            assert!(s.kl <= 0.01 + 1e-12);
        }
        let t = Vec::<f64>::from(&theta.detach());
        assert!((t[0] - 3.0).abs() < 0.05 && (t[1] + 1.0).abs() < 0.05, "{t:?}");
    }

    /// Curvature from a subsample that underestimates the whole batch's (here
    /// by 4x): the full step would overshoot the bound, the line search
    /// shortens it until the whole batch's KL is within it.
    #[test]
    fn a_subsampled_fisher_still_keeps_the_whole_batch_within_the_bound() {
        let theta = Tensor::zeros(&[2], (Kind::Double, tch::Device::Cpu)).set_requires_grad(true);
        let old = theta.detach().copy();
        let target = Tensor::of_slice(&[3.0f64, -1.0]);
        let surrogate = || -(&theta - &target).square().sum(Kind::Double);
        let kl = || kl_to(&old, &theta);
        let sub_kl = || kl_to(&old, &theta) * 0.25;
        let config = TrpoConfig { max_kl: 0.01, ..TrpoConfig::default() };
        let s = step(&[theta.shallow_clone()], &surrogate, &kl, &sub_kl, &config);
        assert!(s.kl <= 0.01 + 1e-12 && s.kl > 0.0, "{s:?}");
        assert!(s.step_fraction < 1.0, "the line search backtracked: {s:?}");
        assert!(s.surrogate_after > s.surrogate_before);
    }
}
