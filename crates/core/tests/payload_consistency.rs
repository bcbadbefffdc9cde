//! The physical-consistency projection of an estimated payload (estimation::consistency), in
//! both metrics: consistent bodies are left bit for bit, inconsistent ones end consistent
//! (mass >= 0, inertia about the centre of mass positive semi-definite with the triangle
//! inequalities), the projection is idempotent and the nearest consistent body in its metric
//! (the payload's keeps the mass and the centre of mass).

use nalgebra::{Matrix3, Matrix4, Rotation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sacm_core::estimation::consistency::{
    from_pseudo_inertia, point_mass_is_consistent, point_mass_second_moment, project_point_mass,
    pseudo_inertia, ConsistencyMetric, ConsistencyProjection,
};
use sacm_core::model::Inertia;

const L: f64 = 0.12;

fn projections() -> [ConsistencyProjection; 2] {
    [
        ConsistencyProjection::scaled(L).unwrap(),
        ConsistencyProjection::mass_and_com_first(),
    ]
}

/// A body a mass density realises: mass, centre of mass, principal second moments
/// `s_i >= 0` (so the principal inertias `s_j + s_k` obey the triangle inequalities), turned.
fn realisable(rng: &mut ChaCha8Rng) -> [f64; 10] {
    let m = rng.random_range(0.05..3.0);
    let c = Vector3::new(
        rng.random_range(-0.2..0.2),
        rng.random_range(-0.2..0.2),
        rng.random_range(-0.2..0.2),
    );
    let s = Vector3::new(
        rng.random_range(0.0..0.01),
        rng.random_range(0.0..0.01),
        rng.random_range(0.0..0.01),
    );
    let principal = Matrix3::from_diagonal(&Vector3::new(s.y + s.z, s.x + s.z, s.x + s.y));
    let r = Rotation3::from_euler_angles(
        rng.random_range(-3.0..3.0),
        rng.random_range(-1.5..1.5),
        rng.random_range(-3.0..3.0),
    )
    .into_inner();
    Inertia::from_mass_com_inertia(m, c, r * principal * r.transpose()).parameters()
}

/// Ten numbers of the right magnitudes with no structure: most are not consistent.
fn arbitrary(rng: &mut ChaCha8Rng) -> [f64; 10] {
    let mut p = [0.0; 10];
    p[0] = rng.random_range(-1.0..3.0);
    for x in &mut p[1..4] {
        *x = rng.random_range(-0.3..0.3);
    }
    for x in &mut p[4..] {
        *x = rng.random_range(-0.05..0.05);
    }
    p
}

/// The projection's metric: the Frobenius norm of `S (J_a - J_b) S`, `S = diag(1/L, 1/L, 1/L, 1)`.
fn distance(a: &[f64; 10], b: &[f64; 10]) -> f64 {
    let s = Matrix4::from_diagonal(&nalgebra::Vector4::new(1.0 / L, 1.0 / L, 1.0 / L, 1.0));
    (s * (pseudo_inertia(a) - pseudo_inertia(b)) * s).norm()
}

#[test]
fn consistent_bodies_are_left_bit_for_bit() {
    for proj in projections() {
        consistent_left_alone(&proj);
    }
}

fn consistent_left_alone(proj: &ConsistencyProjection) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..2000 {
        let p = realisable(&mut rng);
        assert!(proj.is_consistent(&p), "{p:?}");
        let mut q = p;
        assert!(!proj.project(&mut q), "acted on the consistent {p:?}");
        assert_eq!(p, q);
    }
    // Boundary cases: a point mass (J of rank one) and the empty body.
    for p in [
        Inertia::point_mass(1.5, Vector3::new(0.02, -0.03, 0.2)).parameters(),
        [0.0; 10],
    ] {
        let mut q = p;
        assert!(!proj.project(&mut q));
        assert_eq!(p, q);
    }
}

#[test]
fn inconsistent_bodies_end_consistent_and_projecting_again_changes_nothing() {
    for proj in projections() {
        inconsistent_projected(&proj);
    }
}

fn inconsistent_projected(proj: &ConsistencyProjection) {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut inconsistent = 0;
    for _ in 0..2000 {
        let p = arbitrary(&mut rng);
        let before = Inertia::from_parameters(&p).validate("p").is_ok();
        assert_eq!(proj.is_consistent(&p), before, "{p:?}");
        let mut q = p;
        let acted = proj.project(&mut q);
        assert_eq!(acted, !before);
        if !acted {
            continue;
        }
        inconsistent += 1;
        assert!(proj.is_consistent(&q), "{q:?}");
        if proj.metric() == ConsistencyMetric::MassAndComFirst && p[0] > 0.0 {
            // The mass and the first moment (so the centre of mass) are kept.
            assert_eq!(&q[..4], &p[..4]);
        }
        let body = Inertia::from_parameters(&q);
        assert!(body.mass >= 0.0);
        // m >= 0, I_C positive semi-definite, triangle inequalities (Inertia's own checks).
        body.validate("projected").unwrap();
        let mut r = q;
        assert!(!proj.project(&mut r), "the projection acted twice");
        assert_eq!(q, r);
    }
    assert!(
        inconsistent > 500,
        "only {inconsistent} inconsistent samples"
    );
}

#[test]
fn the_projection_is_no_farther_than_any_consistent_body() {
    let proj = ConsistencyProjection::scaled(L).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..200 {
        let p = arbitrary(&mut rng);
        let mut q = p;
        if !proj.project(&mut q) {
            continue;
        }
        let d = distance(&p, &q);
        for _ in 0..50 {
            let b = realisable(&mut rng);
            assert!(d <= distance(&p, &b), "{d} > {}", distance(&p, &b));
        }
        // Along the segment to a consistent body (inside the set), no point is nearer.
        let b = realisable(&mut rng);
        for k in 1..10 {
            let t = k as f64 / 10.0;
            let mut x = [0.0; 10];
            for i in 0..10 {
                x[i] = (1.0 - t) * q[i] + t * b[i];
            }
            assert!(d <= distance(&p, &x) * (1.0 + 1e-12));
        }
    }
}

/// The payload's metric: among the bodies with the same mass and first moment, the
/// projection's second moment about the centre of mass is the nearest (Frobenius).
#[test]
fn mass_and_com_first_is_the_nearest_second_moment_about_the_com() {
    let proj = ConsistencyProjection::mass_and_com_first();
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let sigma_c = |p: &[f64; 10]| {
        let j = pseudo_inertia(p);
        let h = Vector3::new(p[1], p[2], p[3]);
        j.fixed_view::<3, 3>(0, 0).into_owned() - h * h.transpose() / p[0]
    };
    let mut tried = 0;
    while tried < 200 {
        let mut p = arbitrary(&mut rng);
        p[0] = p[0].abs() + 0.05;
        let mut q = p;
        if !proj.project(&mut q) {
            continue;
        }
        tried += 1;
        let d = (sigma_c(&q) - sigma_c(&p)).norm();
        for _ in 0..50 {
            // A realisable body moved to p's mass and first moment.
            let b = realisable(&mut rng);
            let c = Vector3::new(p[1], p[2], p[3]) / p[0];
            let ic = Inertia::from_parameters(&b).inertia_about_com();
            let b = Inertia::from_mass_com_inertia(p[0], c, ic).parameters();
            assert!(d <= (sigma_c(&b) - sigma_c(&p)).norm() * (1.0 + 1e-12));
        }
    }
}

#[test]
fn a_triangle_violation_and_a_negative_mass_are_inconsistent() {
    for proj in projections() {
        violations(&proj);
    }
}

fn violations(proj: &ConsistencyProjection) {
    // Principal moments 0.1, 0.1, 1.0: 0.1 + 0.1 < 1.0, positive definite nonetheless.
    let tri = Inertia::from_mass_com_inertia(
        1.0,
        Vector3::zeros(),
        Matrix3::from_diagonal(&Vector3::new(0.1, 0.1, 1.0)),
    )
    .parameters();
    assert!(!proj.is_consistent(&tri));
    let mut q = tri;
    assert!(proj.project(&mut q));
    let ic = Inertia::from_parameters(&q).inertia_about_com();
    let (a, b, c) = (ic[(0, 0)], ic[(1, 1)], ic[(2, 2)]);
    assert!(a + b >= c - 1e-12 && b + c >= a - 1e-12 && a + c >= b - 1e-12);
    let mut neg = Inertia::point_mass(1.0, Vector3::new(0.1, 0.0, 0.0)).parameters();
    neg[0] = -0.5;
    assert!(!proj.is_consistent(&neg));
    let mut q = neg;
    assert!(proj.project(&mut q));
    assert!(q[0] >= 0.0);
    let mut nan = tri;
    nan[3] = f64::NAN;
    assert!(!proj.is_consistent(&nan));
    assert!(proj.project(&mut nan));
    assert_eq!(nan, [0.0; 10]);
}

#[test]
fn pseudo_inertia_round_trips_and_is_the_second_moment() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let p = realisable(&mut rng);
    let back = from_pseudo_inertia(&pseudo_inertia(&p));
    for i in 0..10 {
        assert!(
            (back[i] - p[i]).abs() <= 1e-15,
            "{i}: {} vs {}",
            back[i],
            p[i]
        );
    }
    // A cloud of point masses: J = sum m_k [x_k; 1][x_k; 1]^T.
    let pts = [
        (0.5, Vector3::new(0.1, 0.0, 0.05)),
        (0.3, Vector3::new(-0.02, 0.07, 0.1)),
        (0.2, Vector3::new(0.0, -0.04, -0.03)),
    ];
    let mut body = Inertia::zero();
    let mut j = Matrix4::zeros();
    for (m, x) in pts {
        body = body.add(&Inertia::point_mass(m, x));
        let v = nalgebra::Vector4::new(x.x, x.y, x.z, 1.0);
        j += m * v * v.transpose();
    }
    assert!((pseudo_inertia(&body.parameters()) - j).norm() < 1e-15);
}

#[test]
fn point_masses_project_to_the_empty_payload_when_their_mass_is_not_positive() {
    let mut p = [1.5, 0.03, -0.01, 0.15];
    assert!(point_mass_is_consistent(&p));
    assert!(!project_point_mass(&mut p));
    assert_eq!(p, [1.5, 0.03, -0.01, 0.15]);
    for bad in [
        [-0.1, 0.03, 0.0, 0.1],
        [0.0, 0.01, 0.0, 0.0],
        [f64::NAN, 0.0, 0.0, 0.0],
    ] {
        let mut q = bad;
        assert!(!point_mass_is_consistent(&q));
        assert!(project_point_mass(&mut q));
        assert_eq!(q, [0.0; 4]);
    }
    // The inertia a point mass's m and h imply is the point's own.
    let c = Vector3::new(0.02, -0.05, 0.17);
    let m = 1.5;
    let d = point_mass_second_moment(m, [m * c.x, m * c.y, m * c.z]);
    let want = Inertia::point_mass(m, c).parameters();
    for k in 0..6 {
        assert!(
            (d[k] - want[4 + k]).abs() < 1e-15,
            "{k}: {} vs {}",
            d[k],
            want[4 + k]
        );
    }
    assert_eq!(point_mass_second_moment(-1.0, [0.1, 0.0, 0.0]), [0.0; 6]);
}

#[test]
fn the_metric_length_must_be_positive() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = ConsistencyProjection::scaled(bad).unwrap_err().to_string();
        assert!(e.contains("consistency length") && e.contains("> 0"), "{e}");
    }
}

/// The payload's sphere (`within`): a near-massless speck 30 m away (a dropped payload's
/// estimate) is pulled onto the sphere with no more second moment than it leaves room for;
/// a body inside is left bit for bit; projecting again changes nothing; an infinite radius
/// is the projection without a sphere, bit for bit.
#[test]
fn a_payload_is_held_within_the_reach() {
    let r = 1.5;
    let proj = ConsistencyProjection::mass_and_com_first().within(r);
    let m = 2e-4;
    let speck = Inertia::from_mass_com_inertia(
        m,
        Vector3::new(30.0, -4.0, 2.0),
        Matrix3::from_diagonal(&Vector3::new(0.05, 0.2, 0.2)),
    )
    .parameters();
    let mut p = speck;
    assert!(proj.project(&mut p));
    assert_eq!(p[0], m, "the mass is kept");
    let h = Vector3::new(p[1], p[2], p[3]);
    assert!(
        (h.norm() / m - r).abs() < 1e-9 * r,
        "the centre of mass on the sphere"
    );
    assert!(
        h.normalize()
            .dot(&Vector3::new(30.0, -4.0, 2.0).normalize())
            > 1.0 - 1e-12
    );
    let j = pseudo_inertia(&p);
    let sigma_trace = j[(0, 0)] + j[(1, 1)] + j[(2, 2)];
    assert!(sigma_trace <= m * r * r * (1.0 + 1e-9), "{sigma_trace}");
    assert!(p[4..].iter().all(|x| x.abs() <= m * r * r), "{p:?}");
    let again = p;
    assert!(!proj.project(&mut p) && p == again, "idempotent");
    // Inside the sphere: untouched.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..100 {
        let b = realisable(&mut rng);
        let mut q = b;
        assert!(!proj.project(&mut q) && q == b);
    }
    // No sphere: the plain projection.
    let plain = ConsistencyProjection::mass_and_com_first();
    for _ in 0..200 {
        let b = arbitrary(&mut rng);
        let (mut x, mut y) = (b, b);
        let acted = plain.project(&mut x);
        assert_eq!(plain.within(f64::INFINITY).project(&mut y), acted);
        assert_eq!(x, y);
    }
}

/// The second moment the sphere leaves room for is the nearest in the Frobenius norm: no
/// body of the same mass and centre of mass inside the sphere is closer.
#[test]
fn the_spheres_second_moment_is_the_nearest_that_fits() {
    let r = 0.5;
    let proj = ConsistencyProjection::mass_and_com_first().within(r);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..200 {
        let m = rng.random_range(0.01..2.0);
        let c = Vector3::new(
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
        );
        let big = Matrix3::from_diagonal(&Vector3::new(
            rng.random_range(0.0..2.0),
            rng.random_range(0.0..2.0),
            rng.random_range(0.0..2.0),
        ));
        let b = Inertia::from_mass_com_inertia(m, c, big).parameters();
        let mut p = b;
        proj.project(&mut p);
        let sig = |q: &[f64; 10]| pseudo_inertia(q).fixed_view::<3, 3>(0, 0).into_owned();
        let d = (sig(&p) - sig(&b)).norm();
        // Candidates: the same mass and centre, a second moment about the centre that fits.
        for _ in 0..20 {
            let s: Vector3<f64> = Vector3::new(
                rng.random_range(0.0..1.0),
                rng.random_range(0.0..1.0),
                rng.random_range(0.0..1.0),
            );
            let room = (m * r * r - m * c.norm_squared()).max(0.0);
            let scale: f64 = rng.random_range(0.0..1.0);
            let s = s * (room / s.sum().max(1e-300)) * scale;
            let principal = Matrix3::from_diagonal(&Vector3::new(s.y + s.z, s.x + s.z, s.x + s.y));
            let cand = Inertia::from_mass_com_inertia(m, c, principal).parameters();
            if (c.norm() <= r) && proj.is_consistent(&cand) {
                assert!(d <= (sig(&cand) - sig(&b)).norm() * (1.0 + 1e-9) + 1e-12);
            }
        }
    }
}
