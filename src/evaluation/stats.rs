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

/// A ratio of sums over units (events over agent-steps, cars that collided
/// over cars) with a percentile bootstrap interval over the units: each unit
/// is (numerator, denominator), resampled whole. The value is the ratio of
/// the totals (0 where nothing was counted), as the point estimate reports it.
pub fn bootstrap_ratio(units: &[(f64, f64)], resamples: usize, rng: &mut impl Rng) -> Interval {
    let ratio = |num: f64, den: f64| if den > 0.0 { num / den } else { 0.0 };
    let n = units.len();
    let (num, den) = units.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let value = ratio(num, den);
    if n == 0 {
        return Interval { value, low: value, high: value };
    }
    let mut draws: Vec<f64> = (0..resamples)
        .map(|_| {
            let (a, b) = (0..n).map(|_| units[rng.gen_range(0..n)]).fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
            ratio(a, b)
        })
        .collect();
    draws.sort_by(f64::total_cmp);
    let at = |q: f64| if draws.is_empty() { value } else { draws[((draws.len() - 1) as f64 * q).round() as usize] };
    Interval { value, low: at(0.025), high: at(0.975) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_ratio_is_of_the_totals_and_its_interval_spans_the_units_ratios() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        // 1 event in 100 steps, 9 in 100: 10 / 200
        let i = bootstrap_ratio(&[(1.0, 100.0), (9.0, 100.0)], 2000, &mut rng);
        assert!((i.value - 0.05).abs() < 1e-12);
        assert!(i.low >= 0.01 - 1e-12 && i.high <= 0.09 + 1e-12 && i.low < i.value && i.value < i.high, "{i:?}");
        // a big unit weighs more than a small one: not the mean of the ratios
        assert!((bootstrap_ratio(&[(0.0, 900.0), (10.0, 100.0)], 10, &mut rng).value - 0.01).abs() < 1e-12);
        let none = bootstrap_ratio(&[(0.0, 50.0); 5], 100, &mut rng);
        assert_eq!((none.value, none.low, none.high), (0.0, 0.0, 0.0));
        assert_eq!(bootstrap_ratio(&[], 10, &mut rng).value, 0.0);
    }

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
