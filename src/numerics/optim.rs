//! Derivative-free minimisation: the Nelder–Mead simplex method with the standard coefficients
//! (reflection 1, expansion 2, contraction ½, shrink ½; Lagarias, Reeds, Wright & Wright,
//! SIAM J. Optim. 9 (1998), §2), for the non-smooth, low-dimensional objectives of decoupling
//! (a maximum over lines of µ) and of the µ upper bound (σ̄ over diagonal scalings).

/// Result of [`nelder_mead`].
#[derive(Debug, Clone)]
pub struct Minimum {
    /// The best point found.
    pub x: Vec<f64>,
    /// Its value.
    pub f: f64,
    /// Function evaluations used.
    pub evaluations: usize,
}

/// Minimise `f` from `x0` with initial simplex edges `step`, until the spread of the simplex's
/// values is below `ftol·(|f_best| + tiny)` and its diameter below `xtol`, or after
/// `max_evals` evaluations. Non-finite values count as +∞.
pub fn nelder_mead(
    mut f: impl FnMut(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    (ftol, xtol): (f64, f64),
    max_evals: usize,
) -> Minimum {
    let n = x0.len();
    let mut eval = |x: &[f64], count: &mut usize| {
        *count += 1;
        let v = f(x);
        if v.is_finite() { v } else { f64::INFINITY }
    };
    let mut evals = 0;
    if n == 0 {
        let v = eval(x0, &mut evals);
        return Minimum { x: Vec::new(), f: v, evaluations: evals };
    }
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let v0 = eval(x0, &mut evals);
    simplex.push((x0.to_vec(), v0));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step;
        let v = eval(&x, &mut evals);
        simplex.push((x, v));
    }
    let combine = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect()
    };
    while evals < max_evals {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (best, worst) = (simplex[0].1, simplex[n].1);
        let diameter = simplex[1..]
            .iter()
            .map(|(x, _)| x.iter().zip(&simplex[0].0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        if (worst - best).abs() <= ftol * (best.abs() + 1e-300) && diameter <= xtol {
            break;
        }
        if diameter <= 1e-15 * (1.0 + simplex[0].0.iter().map(|v| v.abs()).fold(0.0, f64::max)) {
            break;
        }
        // centroid of all but the worst
        let mut c = vec![0.0; n];
        for (x, _) in &simplex[..n] {
            for (ci, xi) in c.iter_mut().zip(x) {
                *ci += xi / n as f64;
            }
        }
        let xw = simplex[n].0.clone();
        let xr = combine(&c, &xw, -1.0);
        let fr = eval(&xr, &mut evals);
        if fr < simplex[0].1 {
            let xe = combine(&c, &xw, -2.0);
            let fe = eval(&xe, &mut evals);
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            // contraction: outside if the reflection improved on the worst, else inside
            let (xc, fc) = if fr < simplex[n].1 {
                let xc = combine(&c, &xw, -0.5);
                let fc = eval(&xc, &mut evals);
                (xc, fc)
            } else {
                let xc = combine(&c, &xw, 0.5);
                let fc = eval(&xc, &mut evals);
                (xc, fc)
            };
            if fc < simplex[n].1.min(fr) {
                simplex[n] = (xc, fc);
            } else {
                let x0 = simplex[0].0.clone();
                for item in simplex.iter_mut().skip(1) {
                    let x = combine(&x0, &item.0, 0.5);
                    let v = eval(&x, &mut evals);
                    *item = (x, v);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, f) = simplex.swap_remove(0);
    Minimum { x, f, evaluations: evals }
}
