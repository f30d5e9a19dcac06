//! How well a model's latent code recovers the true driving style (the
//! driving-styles experiment, beyond the paper): a nearest-centroid
//! classifier from code to style, fitted on the training demonstrations'
//! codes and scored on the validation ones, with its confusion matrix.
use crate::control::Style;

/// Accuracy and confusion (rows: the true style, columns: the predicted one,
/// in `Style::ALL`'s order).
#[derive(Debug, Clone, PartialEq)]
pub struct StyleRecovery {
    pub accuracy: f64,
    pub confusion: [[usize; 4]; 4],
}

fn index(s: Style) -> usize {
    Style::ALL.iter().position(|t| *t == s).expect("every style is in ALL")
}

/// Fits each style's mean code on `train` and labels every `test` code with
/// the nearest mean (squared Euclidean distance; a style absent from
/// `train` is never predicted).
pub fn nearest_centroid(train: &[(Vec<f64>, Style)], test: &[(Vec<f64>, Style)]) -> StyleRecovery {
    let dim = train.first().map_or(0, |(c, _)| c.len());
    let mut sums = [(); 4].map(|_| (vec![0.0; dim], 0usize));
    for (code, style) in train {
        let (sum, n) = &mut sums[index(*style)];
        for (s, c) in sum.iter_mut().zip(code) {
            *s += c;
        }
        *n += 1;
    }
    let centres: Vec<Option<Vec<f64>>> = sums.iter().map(|(sum, n)| (*n > 0).then(|| sum.iter().map(|s| s / *n as f64).collect())).collect();
    let mut confusion = [[0usize; 4]; 4];
    for (code, style) in test {
        let distance = |c: &Vec<f64>| c.iter().zip(code).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        let predicted = centres.iter().enumerate().filter_map(|(k, c)| c.as_ref().map(|c| (k, distance(c)))).min_by(|a, b| a.1.total_cmp(&b.1)).map_or(0, |(k, _)| k);
        confusion[index(*style)][predicted] += 1;
    }
    let correct: usize = (0..4).map(|k| confusion[k][k]).sum();
    StyleRecovery { accuracy: correct as f64 / test.len().max(1) as f64, confusion }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_near_their_styles_mean_are_recovered_and_the_confusion_counts_the_rest() {
        let train = vec![(vec![0.0, 0.0], Style::Aggressive), (vec![0.2, 0.0], Style::Aggressive), (vec![5.0, 5.0], Style::Passive), (vec![-5.0, 5.0], Style::Speeder)];
        let test = vec![(vec![0.1, 0.3], Style::Aggressive), (vec![4.0, 4.0], Style::Passive), (vec![-4.0, 6.0], Style::Speeder), (vec![4.5, 5.5], Style::Tailgater)];
        let r = nearest_centroid(&train, &test);
        assert_eq!(r.accuracy, 0.75);
        assert_eq!(r.confusion[0][0], 1);
        assert_eq!(r.confusion[3][1], 1, "a tailgater taken for the passive centre (no tailgater was trained on)");
    }
}
