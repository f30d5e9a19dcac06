//! The floating-point functions this project calls (sin, cos, atan2, exp, ln,
//! pow, hypot, tanh ...), from the `libm` crate (a port of musl's) instead of
//! the standard library's methods, which call glibc. glibc picks one of
//! several builds of exp, log, pow, sin, cos, tan, atan, atan2 when the
//! process starts, by processor (an FMA build on CPUs that have FMA and AVX2,
//! another on those with FMA4, plain SSE2 else), and those builds differ in
//! the last bit for some inputs: a closed-loop traffic simulation turns that
//! bit into another collision. libm's code is plain arithmetic that Rust
//! compiles without fused multiply-adds, so the same input gives the same
//! bits on every x86-64 machine.
//!
//! Every call site uses these (`math::sin(x)`, not `x.sin()`): the test
//! `no_call_reaches_glibc_libm` below fails on a method call of one of them
//! anywhere in the sources. `sqrt`, `abs`, `floor`, `min`/`max`, `powi` and
//! the conversions stay methods: IEEE 754 makes them exact, or Rust compiles
//! them into plain multiplications.
//!
//! Gaussian draws stay `rand_distr`'s (its ziggurat): it calls exp and ln
//! only to accept or reject a candidate, and a last-bit difference flips such
//! a comparison with odds of about 1e-16; the value drawn is its own arithmetic.

/// A float type libm serves: f64, or f32 (the networks' precision).
pub trait Real: Copy {
    fn libm_sin(self) -> Self;
    fn libm_cos(self) -> Self;
    fn libm_tan(self) -> Self;
    fn libm_atan(self) -> Self;
    fn libm_atan2(self, x: Self) -> Self;
    fn libm_asin(self) -> Self;
    fn libm_acos(self) -> Self;
    fn libm_exp(self) -> Self;
    fn libm_expm1(self) -> Self;
    fn libm_ln(self) -> Self;
    fn libm_log2(self) -> Self;
    fn libm_pow(self, y: Self) -> Self;
    fn libm_hypot(self, y: Self) -> Self;
    fn libm_tanh(self) -> Self;
}

macro_rules! real {
    ($t:ty, $sin:ident, $cos:ident, $tan:ident, $atan:ident, $atan2:ident, $asin:ident, $acos:ident, $exp:ident, $expm1:ident, $log:ident, $log2:ident, $pow:ident, $hypot:ident, $tanh:ident) => {
        impl Real for $t {
            fn libm_sin(self) -> Self { libm::$sin(self) }
            fn libm_cos(self) -> Self { libm::$cos(self) }
            fn libm_tan(self) -> Self { libm::$tan(self) }
            fn libm_atan(self) -> Self { libm::$atan(self) }
            fn libm_atan2(self, x: Self) -> Self { libm::$atan2(self, x) }
            fn libm_asin(self) -> Self { libm::$asin(self) }
            fn libm_acos(self) -> Self { libm::$acos(self) }
            fn libm_exp(self) -> Self { libm::$exp(self) }
            fn libm_expm1(self) -> Self { libm::$expm1(self) }
            fn libm_ln(self) -> Self { libm::$log(self) }
            fn libm_log2(self) -> Self { libm::$log2(self) }
            fn libm_pow(self, y: Self) -> Self { libm::$pow(self, y) }
            fn libm_hypot(self, y: Self) -> Self { libm::$hypot(self, y) }
            fn libm_tanh(self) -> Self { libm::$tanh(self) }
        }
    };
}

#[rustfmt::skip]
real!(f64, sin, cos, tan, atan, atan2, asin, acos, exp, expm1, log, log2, pow, hypot, tanh);
#[rustfmt::skip]
real!(f32, sinf, cosf, tanf, atanf, atan2f, asinf, acosf, expf, expm1f, logf, log2f, powf, hypotf, tanhf);

pub fn sin<F: Real>(x: F) -> F {
    x.libm_sin()
}
pub fn cos<F: Real>(x: F) -> F {
    x.libm_cos()
}
/// (sin x, cos x), as `f64::sin_cos` gives them.
pub fn sin_cos<F: Real>(x: F) -> (F, F) {
    (x.libm_sin(), x.libm_cos())
}
pub fn tan<F: Real>(x: F) -> F {
    x.libm_tan()
}
pub fn atan<F: Real>(x: F) -> F {
    x.libm_atan()
}
/// The angle of (x, y), as `y.atan2(x)`.
pub fn atan2<F: Real>(y: F, x: F) -> F {
    y.libm_atan2(x)
}
pub fn asin<F: Real>(x: F) -> F {
    x.libm_asin()
}
pub fn acos<F: Real>(x: F) -> F {
    x.libm_acos()
}
pub fn exp<F: Real>(x: F) -> F {
    x.libm_exp()
}
/// exp(x) - 1, exact near 0.
pub fn exp_m1<F: Real>(x: F) -> F {
    x.libm_expm1()
}
/// The natural logarithm.
pub fn ln<F: Real>(x: F) -> F {
    x.libm_ln()
}
pub fn log2<F: Real>(x: F) -> F {
    x.libm_log2()
}
/// x to the power y (`x.powf(y)`).
pub fn pow<F: Real>(x: F, y: F) -> F {
    x.libm_pow(y)
}
/// sqrt(x² + y²) without overflow (`x.hypot(y)`).
pub fn hypot<F: Real>(x: F, y: F) -> F {
    x.libm_hypot(y)
}
pub fn tanh<F: Real>(x: F) -> F {
    x.libm_tanh()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_functions_agree_with_the_standard_library_to_a_few_ulps() {
        for i in 0..2000 {
            let x = -20.0 + i as f64 * 0.0201;
            let close = |a: f64, b: f64| a == b || (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs()).max(1e-300) || (a.is_nan() && b.is_nan());
            assert!(close(sin(x), x.sin()) && close(cos(x), x.cos()) && close(atan(x), x.atan()), "{x}");
            assert!(close(exp(x), x.exp()) && close(tanh(x), x.tanh()) && close(atan2(x, 1.5), x.atan2(1.5)), "{x}");
            assert!(close(ln(x.abs() + 0.1), (x.abs() + 0.1).ln()) && close(pow(x.abs(), 1.7), x.abs().powf(1.7)), "{x}");
            assert!(close(hypot(x, 3.0), x.hypot(3.0)) && close(exp_m1(x * 1e-3), (x * 1e-3).exp_m1()), "{x}");
            let xf = x as f32;
            assert!((exp(xf) - xf.exp()).abs() <= 4.0 * f32::EPSILON * xf.exp(), "{x}");
        }
        assert_eq!(sin_cos(0.3), (sin(0.3), cos(0.3)));
    }

    /// Every source file of the project calls these, never the standard
    /// library's methods of the same names (which are glibc's); training
    /// (`src/train`, libtorch's, reproducible on one machine) is left out.
    #[test]
    fn no_call_reaches_glibc_libm() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let names = ["sin", "cos", "sin_cos", "tan", "atan", "atan2", "asin", "acos", "exp", "exp_m1", "exp2", "ln", "ln_1p", "log", "log2", "log10", "powf", "hypot", "tanh", "sinh", "cosh", "cbrt"];
        let mut found = Vec::new();
        let mut dirs = vec![root.join("src"), root.join("ngsim_to_sumo/src"), root.join("tests"), root.join("ngsim_to_sumo/tests")];
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    dirs.push(path);
                } else if path.extension().is_some_and(|e| e == "rs") && !path.ends_with("src/math.rs") && !path.starts_with(root.join("src/train")) {
                    let text = std::fs::read_to_string(&path).unwrap();
                    for (n, line) in text.lines().enumerate() {
                        // a tensor's method (libtorch) is marked so
                        let code = if line.trim_end().ends_with("// a tensor") { "" } else { line.split("//").next().unwrap_or("") };
                        if names.iter().any(|name| code.contains(&format!(".{name}(")) || code.contains(&format!("f64::{name}(")) || code.contains(&format!("f32::{name}("))) {
                            found.push(format!("{}:{}: {}", path.display(), n + 1, line.trim()));
                        }
                    }
                }
            }
        }
        assert!(found.is_empty(), "calls of glibc's libm (use sumo_gail::math):\n{}", found.join("\n"));
    }
}
