//! Random kinematic trees and states for the property tests.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sacm_core::model::{
    Friction, Inertia, JointKind, JointLimits, JointSpec, Model, ModelBuilder, BASE,
};
use sacm_core::spatial::{rpy, Se3};

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn unit(r: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.2 && n < 1.0 {
            return v / n;
        }
    }
}

/// A physically consistent random inertia.
pub fn random_inertia(r: &mut ChaCha8Rng) -> Inertia {
    let m = r.random_range(0.2..5.0);
    let com = Vector3::new(
        r.random_range(-0.3..0.3),
        r.random_range(-0.3..0.3),
        r.random_range(-0.3..0.3),
    );
    let a: f64 = r.random_range(0.01..0.5);
    let b: f64 = r.random_range(0.01..0.5);
    let c: f64 = r.random_range((a - b).abs() + 0.005..a + b);
    let rot = rpy(
        r.random_range(-3.0..3.0),
        r.random_range(-1.5..1.5),
        r.random_range(-3.0..3.0),
    );
    let ic = rot * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * rot.transpose();
    Inertia::from_mass_com_inertia(m, com, ic)
}

/// A random tree of `n` bodies with mixed joint kinds and general axes.
pub fn random_tree(seed: u64, n: usize) -> Model {
    let mut r = rng(seed);
    let mut b = ModelBuilder::new(&format!("random-{seed}"));
    for i in 0..n {
        let parent = if i == 0 || r.random_range(0.0..1.0) < 0.2 {
            if i == 0 {
                BASE
            } else {
                r.random_range(0..i)
            }
        } else {
            i - 1
        };
        let parent = if i > 0 && r.random_range(0.0..1.0) < 0.1 {
            BASE
        } else {
            parent
        };
        let kind = match r.random_range(0..10) {
            0 | 1 => JointKind::Prismatic,
            2 => JointKind::Continuous,
            _ => JointKind::Revolute,
        };
        let axis = if r.random_range(0..3) == 0 {
            [Vector3::x(), Vector3::y(), Vector3::z()][r.random_range(0..3)]
        } else {
            unit(&mut r)
        };
        let placement = Se3::new(
            rpy(
                r.random_range(-3.0..3.0),
                r.random_range(-1.5..1.5),
                r.random_range(-3.0..3.0),
            ),
            Vector3::new(
                r.random_range(-0.5..0.5),
                r.random_range(-0.5..0.5),
                r.random_range(-0.5..0.5),
            ),
        );
        let mut spec = JointSpec::new(
            &format!("j{i}"),
            kind,
            parent,
            placement,
            axis,
            random_inertia(&mut r),
        );
        spec.limits = JointLimits::default();
        spec.friction = Friction::default();
        // Half the joints carry a rotor (armature), so every identity covers it.
        if r.random_range(0..2) == 0 {
            spec.armature = r.random_range(0.0..0.5);
        }
        b.add_joint(spec);
    }
    b.add_frame("tip", n - 1, Se3::translation(Vector3::new(0.1, -0.2, 0.3)));
    b.build().expect("random tree is valid")
}

pub struct State {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub tau: Vec<f64>,
}

pub fn random_state(seed: u64, n: usize) -> State {
    let mut r = rng(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut v = |lo: f64, hi: f64| (0..n).map(|_| r.random_range(lo..hi)).collect::<Vec<_>>();
    State {
        q: v(-3.0, 3.0),
        qd: v(-2.0, 2.0),
        qdd: v(-4.0, 4.0),
        tau: v(-10.0, 10.0),
    }
}

/// Largest absolute entry, at least 1: tolerances are relative to it.
pub fn scale(x: &[f64]) -> f64 {
    x.iter().fold(1.0f64, |a, v| a.max(v.abs()))
}
