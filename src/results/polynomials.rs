//! Evaluating a quantity's polynomials in the sensor temperature: the value, its 1σ, and the
//! facility errors' signed changes, as `apply` and the test vectors evaluate them.

use super::instrument::Polynomials;
use super::thermal::OneSigmaFrom;

/// `Σ c_k T^k` of ascending `coefficients` at `temperature_c` (Horner's scheme), 0 for none.
pub fn polynomial_at(coefficients: Option<&[f64]>, temperature_c: f64) -> f64 {
    coefficients.map_or(0.0, |c| {
        c.iter().rev().fold(0.0, |acc, c| acc * temperature_c + c)
    })
}

impl Polynomials {
    /// The signed change on `axis` at `temperature_c` that the facility error `component`
    /// makes, 0 where the file gives none.
    pub fn systematic_change(&self, component: &str, axis: usize, temperature_c: f64) -> f64 {
        polynomial_at(self.systematic_coefficients(component, axis), temperature_c)
    }

    /// The coefficients (ascending) of [`Self::systematic_change`], where the file gives them:
    /// looked up once by a caller that evaluates them at many temperatures.
    pub fn systematic_coefficients(&self, component: &str, axis: usize) -> Option<&[f64]> {
        self.parts
            .as_ref()
            .and_then(|p| p.systematic_components.get(component))
            .and_then(|change| change.get(axis))
            .map(Vec::as_slice)
    }

    /// The facility errors the file gives a change for.
    pub fn systematic_names(&self) -> impl Iterator<Item = &String> {
        self.parts
            .iter()
            .flat_map(|p| p.systematic_components.keys())
    }

    /// The 1σ on `axis` at `temperature_c` of what differs from run to run, without the
    /// facility's part (which `apply` takes from the signed components, the same draw for
    /// every quantity): [`Self::std`] where the coefficients' 1σ is the runs' scatter; where
    /// it is the total of an exactly determined fit, its statistical and reproducibility parts.
    pub fn std_without_systematic(&self, axis: usize, temperature_c: f64) -> f64 {
        let parts = self.parts.as_ref();
        if self.coefficient_std_from != OneSigmaFrom::Scatter.name()
            && let Some(parts) =
                parts.filter(|p| p.statistical.is_some() || p.reproducibility.is_some())
        {
            let at = |part: &Option<Vec<Vec<f64>>>| -> f64 {
                part.as_ref().and_then(|p| p.get(axis)).map_or(0.0, |c| {
                    c.iter()
                        .enumerate()
                        .map(|(k, s)| (s * temperature_c.powi(k as i32)).powi(2))
                        .sum()
                })
            };
            let scatter = self.residual_std.as_ref().map_or(0.0, |s| s[axis]);
            return (at(&parts.statistical) + at(&parts.reproducibility) + scatter * scatter)
                .sqrt();
        }
        self.std(axis, temperature_c)
    }

    /// The value on `axis` at `temperature_c`.
    pub fn value(&self, axis: usize, temperature_c: f64) -> f64 {
        self.coefficients[axis]
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * temperature_c + c)
    }

    /// The 1σ of a run's value on `axis` at `temperature_c`: the fit's uncertainty there
    /// (`√(xᵀ C x)`, `x = (1, T, …)`) and the scatter of one run about the fit, in quadrature.
    /// Without a covariance, the coefficients' 1σ are taken as independent (an upper bound
    /// for a positively correlated pair, which centred temperatures make rare).
    pub fn std(&self, axis: usize, temperature_c: f64) -> f64 {
        let powers: Vec<f64> = (0..self.coefficients[axis].len())
            .map(|k| temperature_c.powi(k as i32))
            .collect();
        let fit_var = match &self.covariance {
            Some(c) => {
                let c = &c[axis];
                let mut v = 0.0;
                for (i, xi) in powers.iter().enumerate() {
                    for (j, xj) in powers.iter().enumerate() {
                        v += xi * c[i][j] * xj;
                    }
                }
                v.max(0.0)
            }
            None => powers
                .iter()
                .zip(&self.coefficient_std[axis])
                .map(|(x, s)| (x * s).powi(2))
                .sum(),
        };
        let scatter = self.residual_std.as_ref().map_or(0.0, |s| s[axis]);
        (fit_var + scatter * scatter).sqrt()
    }
}
