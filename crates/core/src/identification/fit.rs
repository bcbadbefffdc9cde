//! `identify`: the plain weighted least-squares fit of the base parameters with friction and
//! offsets, its cross-validation against the raw torques, and the physically consistent fit.
//!
//! - Train on the leading share of the prepared samples, test on the rest.
//! - Weights: an ordinary least-squares pass gives each joint's residual standard deviation
//!   `sigma_j` on the training samples; the weighted pass scales joint `j`'s rows by
//!   `1 / sigma_j` (each joint's noise; Gautier's weighted least squares), so the weighted
//!   residual is about unit variance and the covariance of the estimate is
//!   `s^2 (R^T R)^-1` with `s^2` the weighted residual sum over `m - p`.
//! - The consistent fit minimises the same weighted residual over every unknown column of the
//!   full vector, each estimated body's pseudo-inertia positive semi-definite and the friction
//!   coefficients non-negative ([`super::consistent`]); the full vector's null space is fixed by a
//!   pull toward the given model ([`PRIOR_WEIGHT`]).

use nalgebra::{DMatrix, DVector};

use super::batch::{Columns, QrAccumulator, Regression};
use super::consistent::ConsistentProblem;
use super::log::RobotLog;
use super::prepare::{prepare, FilterReport, PrepareConfig, Prepared};
use super::IdentError;
use crate::estimation::{FrictionColumns, Unknowns};
use crate::model::{Model, PARAMS_PER_BODY};

/// What `identify` estimates and how it splits the log.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifyConfig {
    /// Default [`Unknowns::AllBodies`].
    pub unknowns: Unknowns,
    /// Default viscous and Coulomb.
    pub friction: FrictionColumns,
    /// A constant torque offset per joint. Default true.
    pub offsets: bool,
    /// Leading share of the samples fitted; the rest tests. Default 0.5.
    pub train: f64,
    pub prepare: PrepareConfig,
    /// Also fit the physically consistent variant. Default true.
    pub consistent: bool,
}

impl Default for IdentifyConfig {
    fn default() -> Self {
        Self {
            unknowns: Unknowns::AllBodies,
            friction: FrictionColumns {
                viscous: true,
                coulomb: true,
            },
            offsets: true,
            train: 0.5,
            prepare: PrepareConfig::default(),
            consistent: true,
        }
    }
}

/// The physically consistent fit.
#[derive(Clone, Debug, PartialEq)]
pub struct ConsistentResult {
    /// Every unknown column, friction, offsets (names: [`Identification::full_names`]).
    pub x: Vec<f64>,
    /// Its base parameters (comparable with [`Identification::theta`]).
    pub base: Vec<f64>,
    /// The estimated bodies' effective parameters (model body index, 10 parameters; for a
    /// payload, the tip body with the payload added).
    pub bodies: Vec<(usize, [f64; PARAMS_PER_BODY])>,
    pub test_residual_rms: Vec<f64>,
    pub prediction: Vec<f64>,
    /// Upper bound of the objective's distance from the optimum.
    pub gap_bound: f64,
    pub min_eigenvalue: Vec<f64>,
}

/// The result of `identify`.
#[derive(Clone, Debug, PartialEq)]
pub struct Identification {
    /// Base parameters, then friction, then offsets.
    pub names: Vec<String>,
    /// Each base parameter's combination of full-vector entries.
    pub combinations: Vec<String>,
    pub theta: Vec<f64>,
    /// Standard deviations of `theta`, from the sandwich covariance `C S C`
    /// (`C = (A_w^T A_w)^-1`, `S` the score's batch-means covariance over blocks of the
    /// residual's correlation length, [`Regression::score_covariance`]): valid for the
    /// correlated residual a filter leaves, where `s^2 C` is not.
    pub std: Vec<f64>,
    /// Each joint's residual standard deviation (the weights' inverse), N m.
    pub noise: Vec<f64>,
    pub train_residual_rms: Vec<f64>,
    pub test_residual_rms: Vec<f64>,
    pub model_residual_rms: Vec<f64>,
    /// The unweighted (ordinary) least-squares fit's test residual, the baseline.
    pub ols_test_residual_rms: Vec<f64>,
    /// If the given model were the truth (a log of a simulation of it), an upper bound of the
    /// relative error `||theta - theta*|| / ||theta*||` of the plain fit (base parameters,
    /// friction, offsets): `cond(A_w) ||r*|| / ||A_w theta*||`, `r*` the weighted residual of
    /// the given model on the training samples (the least-squares perturbation bound).
    pub truth_bound: f64,
    /// The plain fit's and the given model's torques on the test samples (`len x n`).
    pub prediction: Vec<f64>,
    pub model_prediction: Vec<f64>,
    /// The test samples' times and raw torques (`len x n`).
    pub test_t: Vec<f64>,
    pub test_tau: Vec<f64>,
    pub train_samples: usize,
    pub test_samples: usize,
    /// Of the weighted base regressor.
    pub condition_number: f64,
    pub filter: FilterReport,
    pub full_names: Vec<String>,
    pub consistent: Option<ConsistentResult>,
    /// The number of rigid base parameters.
    pub rigid: usize,
}

fn solve(acc: &QrAccumulator, names: &[String]) -> Result<(DVector<f64>, f64), IdentError> {
    let svd = acc.r.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let (kmin, smin) = svd.singular_values.argmin();
    // Numerical rank as numpy's matrix_rank: s_max max(m, p) eps.
    let tol = smax * acc.rows.max(acc.r.ncols()) as f64 * f64::EPSILON;
    if smin <= tol {
        let v = svd.v_t.as_ref().map(|vt| vt.row(kmin).transpose());
        let worst = v.map_or(0, |v| v.iamax());
        return Err(IdentError::Numerical {
            what: "the log".into(),
            why: format!(
                "does not excite '{}' (the regressor's smallest singular value {smin:e} is at rounding level of the largest {smax:e}): a longer or richer motion, or fewer unknowns",
                names.get(worst).map_or("?", |s| s.as_str())
            ),
        });
    }
    let theta = acc
        .r
        .solve_upper_triangular(&acc.qtb)
        .ok_or_else(|| IdentError::Numerical {
            what: "the least-squares solve".into(),
            why: "singular triangular factor".into(),
        })?;
    Ok((theta, smax / smin))
}

/// Identifies `model`'s unknowns from `log`.
pub fn identify(
    model: &Model,
    log: &RobotLog,
    cfg: &IdentifyConfig,
) -> Result<Identification, IdentError> {
    if !(cfg.train > 0.0 && cfg.train < 1.0) {
        return Err(IdentError::Config {
            field: "train".into(),
            value: cfg.train.to_string(),
            expected: "a share in (0, 1)".into(),
        });
    }
    let n = model.dof();
    let prep: Prepared = prepare(log, n, &cfg.prepare)?;
    let mut reg = Regression::new(model, &cfg.unknowns, cfg.friction, cfg.offsets)?;
    let len = prep.len();
    let split = ((len as f64) * cfg.train).round() as usize;
    let p = reg.width(Columns::Base);
    let names = reg.names(model, Columns::Base);
    if split * n <= p || len - split == 0 {
        return Err(IdentError::Length {
            what: "the training share of the log (samples x joints)".into(),
            got: split * n,
            expected: format!("more than the {p} unknowns, and a test share left"),
        });
    }
    let train = 0..split;
    let test = split..len;
    // Pass 1: ordinary least squares, for each joint's noise.
    let mut acc = QrAccumulator::new(p);
    reg.fold(
        model,
        &prep,
        train.clone(),
        Columns::Base,
        &vec![1.0; n],
        &mut acc,
    )?;
    let (theta0, _) = solve(&acc, &names)?;
    // Against the prepared torque (what is fitted), for the weights.
    let (noise, _) = reg.residual_rms(
        model,
        &prep,
        train.clone(),
        Columns::Base,
        theta0.as_slice(),
        false,
    )?;
    let floor = noise.iter().cloned().fold(0.0, f64::max) * f64::EPSILON;
    let weights: Vec<f64> = noise
        .iter()
        .map(|s| 1.0 / s.max(floor).max(f64::MIN_POSITIVE))
        .collect();
    // Pass 2: weighted.
    let mut acc = QrAccumulator::new(p);
    reg.fold(
        model,
        &prep,
        train.clone(),
        Columns::Base,
        &weights,
        &mut acc,
    )?;
    let (theta, cond) = solve(&acc, &names)?;
    // The covariance by the sandwich: the residual is correlated (filtered: over about
    // `1 / (2 f_c)` s; unfiltered: the discretisation error follows the motion), so blocks of
    // that length (at least two blocks per unknown) give its long-run covariance.
    let corr = prep.filter.cutoff_hz.map_or(usize::MAX, |f| {
        (1.0 / (2.0 * f * prep.filter.h)).ceil() as usize
    });
    let block = corr.min(split / (2 * p)).max(1);
    let s_mat = reg.score_covariance(
        model,
        &prep,
        train.clone(),
        Columns::Base,
        theta.as_slice(),
        &weights,
        block,
    )?;
    let rinv = acc
        .r
        .solve_upper_triangular(&DMatrix::identity(p, p))
        .unwrap_or_else(|| DMatrix::zeros(p, p));
    let c = &rinv * rinv.transpose();
    let cov = &c * s_mat * &c;
    let std: Vec<f64> = (0..p).map(|i| cov[(i, i)].max(0.0).sqrt()).collect();
    let (train_rms, _) = reg.residual_rms(
        model,
        &prep,
        train.clone(),
        Columns::Base,
        theta.as_slice(),
        true,
    )?;
    let (test_rms, prediction) = reg.residual_rms(
        model,
        &prep,
        test.clone(),
        Columns::Base,
        theta.as_slice(),
        true,
    )?;
    // The given model: its own theta, no offsets.
    let mut theta_model = vec![0.0; p];
    reg.parameterization()
        .theta_of(model, &mut theta_model[..reg.parameterization().count()]);
    let (model_rms, model_prediction) = reg.residual_rms(
        model,
        &prep,
        test.clone(),
        Columns::Base,
        &theta_model,
        true,
    )?;
    let (ols_rms, _) = reg.residual_rms(
        model,
        &prep,
        test.clone(),
        Columns::Base,
        theta0.as_slice(),
        true,
    )?;
    // If the given model is the truth: ||d theta|| / ||theta|| <= cond ||r*|| / ||W theta*||.
    let (r_star, explained) = reg.weighted_norms(
        model,
        &prep,
        train.clone(),
        Columns::Base,
        &theta_model,
        &weights,
    )?;
    let truth_bound = cond * r_star / explained;
    let par = reg.parameterization();
    let combinations = (0..par.rigid_count())
        .map(|i| par.combination(model, i))
        .collect();
    let rigid = par.rigid_count();
    let full_names = reg.names(model, Columns::Full);
    let consistent = if cfg.consistent {
        Some(consistent_fit(
            &mut reg,
            model,
            &prep,
            (train, test.clone()),
            &weights,
        )?)
    } else {
        None
    };
    let test_t = prep.t[test.clone()].to_vec();
    let test_tau = prep.tau_raw[test.start * n..test.end * n].to_vec();
    Ok(Identification {
        names,
        combinations,
        theta: theta.as_slice().to_vec(),
        std,
        noise,
        train_residual_rms: train_rms,
        test_residual_rms: test_rms,
        model_residual_rms: model_rms,
        ols_test_residual_rms: ols_rms,
        truth_bound,
        prediction,
        model_prediction,
        test_t,
        test_tau,
        train_samples: split,
        test_samples: len - split,
        condition_number: cond,
        filter: prep.filter.clone(),
        full_names,
        consistent,
        rigid,
    })
}

/// The consistent fit's prior: a Gaussian about the given model with each parameter's standard
/// deviation its own size `s_k` (weight `1 / s_k^2` against the weighted residual's unit
/// variance). It holds the directions the data do not see (the barrier alone would push them
/// off to infinity: `-log det J` falls without bound as a body grows) and moves an identified
/// direction of standard deviation `sigma` by at most `sigma (sigma / s)` from the plain fit,
/// far below its own deviation. Sizes: a body's mass `m` (the arm's mean body mass where the
/// model gives none, as for a payload), first moments `m L`, second moments `m L^2` (`L` the
/// body's radius of gyration about its origin, else the arm's mean); a viscous coefficient
/// the joint's torque RMS over its velocity RMS, a Coulomb coefficient and an offset the
/// torque RMS.
fn prior_precision(
    model: &Model,
    reg: &Regression,
    prep: &Prepared,
    train: &std::ops::Range<usize>,
    cols: &[usize],
    p: usize,
) -> DVector<f64> {
    let n = model.dof();
    let masses: Vec<f64> = (0..n).map(|b| model.inertia(b).parameters()[0]).collect();
    let radius = |b: usize| {
        let q = model.inertia(b).parameters();
        (q[0] > 0.0).then(|| ((q[4] + q[6] + q[9]) / (2.0 * q[0])).max(0.0).sqrt())
    };
    let with_mass: Vec<usize> = (0..n).filter(|&b| masses[b] > 0.0).collect();
    let mean_mass = if with_mass.is_empty() {
        1.0
    } else {
        masses.iter().sum::<f64>() / with_mass.len() as f64
    };
    let radii: Vec<f64> = with_mass
        .iter()
        .filter_map(|&b| radius(b))
        .filter(|r| *r > 0.0)
        .collect();
    let mean_radius = if radii.is_empty() {
        0.1
    } else {
        radii.iter().sum::<f64>() / radii.len() as f64
    };
    let payload = reg.parameterization().payload().is_some();
    let mut scale = vec![1.0; p];
    for (k, &c) in cols.iter().enumerate() {
        let b = c / PARAMS_PER_BODY;
        let (m, l) = match (payload, radius(b)) {
            (false, Some(r)) if r > 0.0 => (masses[b], r),
            _ => (mean_mass, mean_radius),
        };
        scale[k] = match c % PARAMS_PER_BODY {
            0 => m,
            1..=3 => m * l,
            _ => m * l * l,
        };
    }
    // Per joint: the prepared torque's and the velocity's RMS over the training samples.
    let rms = |v: &[f64], j: usize| {
        let s: f64 = train.clone().map(|k| v[k * n + j].powi(2)).sum();
        (s / train.len().max(1) as f64).sqrt()
    };
    let tau: Vec<f64> = (0..n).map(|j| rms(&prep.tau, j)).collect();
    let tau_max = tau
        .iter()
        .cloned()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let tau: Vec<f64> = tau
        .iter()
        .map(|t| if *t > 0.0 { *t } else { tau_max })
        .collect();
    let fr = reg.parameterization().friction();
    let mut k = reg.friction_start(Columns::Full);
    if fr.viscous {
        for j in 0..n {
            let v = rms(&prep.qd, j);
            scale[k] = if v > 0.0 { tau[j] / v } else { tau[j] };
            k += 1;
        }
    }
    if fr.coulomb {
        for j in 0..n {
            scale[k] = tau[j];
            k += 1;
        }
    }
    if reg.offsets() {
        for j in 0..n {
            scale[k] = tau[j];
            k += 1;
        }
    }
    DVector::from_iterator(p, scale.iter().map(|s| 1.0 / (s * s)))
}

/// The consistent fit's duality gap, in units of the weighted residual's variance: the
/// objective is a negative log-likelihood (unit-variance residuals, the prior's Gaussian), so a
/// gap of a thousandth of a unit is statistically nothing, and it resolves the prior's terms,
/// which are of order one.
const GAP: f64 = 1e-3;

fn consistent_fit(
    reg: &mut Regression,
    model: &Model,
    prep: &Prepared,
    (train, test): (std::ops::Range<usize>, std::ops::Range<usize>),
    weights: &[f64],
) -> Result<ConsistentResult, IdentError> {
    let n = model.dof();
    let p = reg.width(Columns::Full);
    let mut acc = QrAccumulator::new(p);
    let train_range = train.clone();
    reg.fold(model, prep, train, Columns::Full, weights, &mut acc)?;
    let par = reg.parameterization().clone();
    let cols = par.columns().to_vec();
    // The prior: the given model (for a payload: none, zero).
    let mut prior = DVector::zeros(p);
    let pi = model.parameters();
    if par.payload().is_none() {
        for (k, &c) in cols.iter().enumerate() {
            prior[k] = pi[c];
        }
    }
    let fr = par.friction();
    let mut k = reg.friction_start(Columns::Full);
    let mut nonneg = Vec::new();
    if fr.viscous {
        for j in model.joints() {
            prior[k] = j.friction.viscous;
            nonneg.push(k);
            k += 1;
        }
    }
    if fr.coulomb {
        for j in model.joints() {
            prior[k] = j.friction.coulomb;
            nonneg.push(k);
            k += 1;
        }
    }
    // Whole bodies among the columns: a pseudo-inertia block each.
    let mut bodies = Vec::new();
    let mut body_of = Vec::new();
    let mut i = 0;
    while i + PARAMS_PER_BODY <= cols.len() {
        let b = cols[i] / PARAMS_PER_BODY;
        if cols[i].is_multiple_of(PARAMS_PER_BODY) && cols[i + PARAMS_PER_BODY - 1] == cols[i] + 9 {
            let mut idx = [0; PARAMS_PER_BODY];
            for (t, v) in idx.iter_mut().enumerate() {
                *v = i + t;
            }
            bodies.push(idx);
            body_of.push(b);
            i += PARAMS_PER_BODY;
        } else {
            i += 1;
        }
    }
    // The folded problem `||R x - Q^T b||^2` less the constant residual sum of squares: one
    // zero row carrying `sqrt(rss)` puts it back, so that the solver's relative gap is relative
    // to the whole weighted residual (what the held-out comparison sees).
    let m = acc.r.nrows();
    let mut a = DMatrix::zeros(m + 1, p);
    a.view_mut((0, 0), (m, p)).copy_from(&acc.r);
    let mut b = DVector::zeros(m + 1);
    b.rows_mut(0, m).copy_from(&acc.qtb);
    b[m] = acc.rss.sqrt();
    // The prior's precision, floored at sqrt(eps) of each column's data curvature: the Newton
    // system's condition number then stays within 1 / sqrt(eps) (half the digits left), and a
    // coordinate the data see moves by at most sqrt(eps) of its distance from the prior.
    let d = prior_precision(model, reg, prep, &train_range, &cols, p);
    let d = DVector::from_iterator(
        p,
        (0..p).map(|k| d[k].max(f64::EPSILON.sqrt() * acc.r.column(k).norm_squared())),
    );
    let problem = ConsistentProblem {
        a: &a,
        b: &b,
        bodies: bodies.clone(),
        nonnegative: nonneg,
        prior: &prior,
        prior_weight: 1.0,
        prior_scale: Some(&d),
    };
    // The relative gap that makes the absolute one GAP: the objective is at least the
    // unconstrained minimum, rss / 2.
    let tol = (GAP / (0.5 * acc.rss).max(f64::MIN_POSITIVE)).clamp(f64::EPSILON, 0.5);
    let fit = problem.solve(tol)?;
    let x: Vec<f64> = fit.x.as_slice().to_vec();
    // Base parameters of the fit.
    // (`to_base` reads the unknown columns only.)
    let mut full = vec![0.0; pi.len()];
    for (k, &c) in cols.iter().enumerate() {
        full[c] = x[k];
    }
    let mut base = vec![0.0; par.rigid_count()];
    par.base().to_base(&full, &mut base);
    let mut body_params = Vec::new();
    for (idx, &b) in bodies.iter().zip(&body_of) {
        let mut bp = [0.0; PARAMS_PER_BODY];
        for (t, &ix) in idx.iter().enumerate() {
            bp[t] = x[ix];
            if par.payload().is_some() {
                bp[t] += par.known()[PARAMS_PER_BODY * b + t];
            }
        }
        body_params.push((b, bp));
    }
    let (test_rms, prediction) = reg.residual_rms(model, prep, test, Columns::Full, &x, true)?;
    debug_assert!(prediction.len().is_multiple_of(n.max(1)));
    Ok(ConsistentResult {
        x,
        base,
        bodies: body_params,
        test_residual_rms: test_rms,
        prediction,
        gap_bound: fit.gap_bound,
        min_eigenvalue: fit.min_eigenvalue,
    })
}
