//! The deviation budget of `smooth` and `average`: exactly one of `--sigma`, `--sse`,
//! `--lambda`, `--max-deviation` (σ estimated from the data when none is given).

use clap::Args;
use pointweave::smooth::{Budget, DeviationNorm};

use super::UsageError;

/// How far the result may deviate from the data.
#[derive(Args, Debug, Clone)]
pub struct BudgetArgs {
    /// Noise level σ per coordinate in data units, or `auto` to estimate it (the default
    /// budget): the result deviates from the data by the noise's normal part, `S* = c·n·σ²`.
    #[arg(long, value_name = "auto|S", conflicts_with_all = ["sse", "lambda", "max_deviation"])]
    pub sigma: Option<String>,
    /// The sum of squared deviations to reach, in data units squared.
    #[arg(long, value_name = "S", conflicts_with_all = ["lambda", "max_deviation"])]
    pub sse: Option<f64>,
    /// The regularization weight λ itself (`inf` for the limit: centroid, harmonic surface, line).
    #[arg(long, value_name = "L", conflicts_with = "max_deviation")]
    pub lambda: Option<f64>,
    /// The smoothest result with every point within E of its input position (data units).
    #[arg(long, value_name = "E")]
    pub max_deviation: Option<f64>,
    /// With --max-deviation: bound every coordinate's deviation instead of the distance.
    #[arg(long, requires = "max_deviation")]
    pub per_coordinate: bool,
}

impl BudgetArgs {
    /// The budget the flags ask for (σ estimated when none is given).
    ///
    /// # Errors
    /// A [`UsageError`] for a value that is not a non-negative number.
    pub fn budget(&self) -> Result<Budget, UsageError> {
        if let Some(e) = self.max_deviation {
            if !(e >= 0.0 && e.is_finite()) {
                return Err(UsageError(format!("--max-deviation {e}: expected a non-negative number")));
            }
            let norm = if self.per_coordinate { DeviationNorm::PerCoordinate } else { DeviationNorm::Euclidean };
            return Ok(Budget::MaxDeviation { epsilon: e, norm });
        }
        if let Some(l) = self.lambda {
            if l.is_nan() || l < 0.0 {
                return Err(UsageError(format!("--lambda {l}: expected a non-negative number or inf")));
            }
            return Ok(Budget::Lambda(l));
        }
        if let Some(s) = self.sse {
            if !(s >= 0.0 && s.is_finite()) {
                return Err(UsageError(format!("--sse {s}: expected a non-negative number")));
            }
            return Ok(Budget::Sse(s));
        }
        match self.sigma.as_deref() {
            None | Some("auto") => Ok(Budget::SigmaAuto),
            Some(s) => match s.parse::<f64>() {
                Ok(v) if v >= 0.0 && v.is_finite() => Ok(Budget::Sigma(v)),
                _ => Err(UsageError(format!("--sigma {s}: expected `auto` or a non-negative number"))),
            },
        }
    }
}
