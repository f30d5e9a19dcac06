//! Small statistics the evaluation needs, pure and tested on hand cases.
use rand::Rng;

/// A value and its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub value: f64,
    pub low: f64,
    pub high: f64,
}

/// The RMSE over units (scenes) from each unit's mean squared error, with a
/// percentile bootstrap interval (units resampled with replacement,
/// `resamples` times). NaN everywhere without units.
pub fn bootstrap_rmse(unit_mse: &[f64], resamples: usize, rng: &mut impl Rng) -> Interval {
    let n = unit_mse.len();
    if n == 0 {
        return Interval { value: f64::NAN, low: f64::NAN, high: f64::NAN };
    }
    let rmse = |sum: f64| (sum / n as f64).sqrt();
    let value = rmse(unit_mse.iter().sum());
    let mut draws: Vec<f64> = (0..resamples).map(|_| rmse((0..n).map(|_| unit_mse[rng.gen_range(0..n)]).sum())).collect();
    draws.sort_by(f64::total_cmp);
    let at = |q: f64| if draws.is_empty() { value } else { draws[((draws.len() - 1) as f64 * q).round() as usize] };
    Interval { value, low: at(0.025), high: at(0.975) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_rmse_is_over_units_and_its_interval_holds_it() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        // mean squares 1, 4, 9, 16: RMSE sqrt(7.5)
        let i = bootstrap_rmse(&[1.0, 4.0, 9.0, 16.0], 2000, &mut rng);
        assert!((i.value - 7.5f64.sqrt()).abs() < 1e-12);
        assert!(i.low < i.value && i.value < i.high, "{i:?}");
        // resampling can only pick values in [1, 16]
        assert!(i.low >= 1.0 && i.high <= 4.0, "{i:?}");
        let same = bootstrap_rmse(&[4.0; 10], 100, &mut rng);
        assert_eq!((same.value, same.low, same.high), (2.0, 2.0, 2.0));
        assert!(bootstrap_rmse(&[], 10, &mut rng).value.is_nan());
    }

    #[test]
    fn more_units_give_a_narrower_interval() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let few: Vec<f64> = (0..5).map(|i| (i % 3) as f64).collect();
        let many: Vec<f64> = (0..500).map(|i| (i % 3) as f64).collect();
        let (a, b) = (bootstrap_rmse(&few, 1000, &mut rng), bootstrap_rmse(&many, 1000, &mut rng));
        assert!(b.high - b.low < 0.5 * (a.high - a.low), "{a:?} {b:?}");
    }
}
