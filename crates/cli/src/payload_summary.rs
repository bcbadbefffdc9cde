//! The lines `sacm run` prints of the payload (the value is sacm_io::run_summary's).

use sacm_core::sim::RunOutput;
use sacm_io::run_summary::RunPayload;

/// What `sacm run` prints of the payload.
pub fn print(p: &RunPayload, out: &RunOutput) {
    let r = &p.report;
    let e = &r.exports;
    let t = &e.tip;
    let v = |x: &[f64]| {
        x.iter()
            .map(|v| format!("{v:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    outln!(
        "payload ({}, {} at t = {} s) in frame {}: mass {:.4} kg, com [{}] m, {}; consistency projections during the run: {}",
        r.kind.name(),
        p.value,
        p.t,
        e.tip_frame,
        t.mass,
        v(t.com.as_slice()),
        if r.consistent {
            "consistent".to_string()
        } else {
            "not consistent: projected for the report".to_string()
        },
        out.counters.consistency_projections
    );
    if !r.not_identifiable.is_empty() {
        outln!(
            "  not identifiable on this arm (reported as 0): {}",
            r.not_identifiable.join(", ")
        );
    }
    outln!(
        "  libfranka setLoad({:.6}, {{{}}}, {{{}}})  // flange frame {}",
        e.franka.load_mass,
        v(&e.franka.f_x_cload),
        v(&e.franka.load_inertia),
        e.franka_frame
    );
    outln!(
        "  UR set_payload({:.6}, [{}])  # tool flange frame {}",
        e.ur.mass,
        v(&e.ur.cog),
        e.ur_frame
    );
    out!("{}", e.urdf);
}
