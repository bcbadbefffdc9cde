//! The built-in scenarios (their TOML in `crates/io/scenarios/`) and the default ones.

/// Built-in scenarios: name, one line, TOML text.
pub const BUILTIN_SCENARIOS: [(&str, &str, &str); 20] = [
    (
        "switching-cycle",
        "the full switching cycle of Figure 3.2: PD -> adaptive, grasp 15 -> 25 kg, back to PD and to adaptive, then a drop",
        include_str!("../../scenarios/switching-cycle.toml"),
    ),
    (
        "switching-cycle-puma",
        "the switching cycle on the PUMA 560: 3 kg payload, drop to 0.5 kg at t = 8 s, grasp 3 kg at t = 16 s",
        include_str!("../../scenarios/switching-cycle-puma.toml"),
    ),
    (
        "ct-tracking",
        "thesis arm (set 4.79) tracking Eq. 4.80 under computed torque with the exact model",
        include_str!("../../scenarios/ct-tracking.toml"),
    ),
    (
        "ct-payload-drop",
        "the same after the payload drops 10 -> 5 kg at t = 1 s, the model left at 10 kg (the failure of Figure 3.1)",
        include_str!("../../scenarios/ct-payload-drop.toml"),
    ),
    (
        "pd-regulation",
        "PD (Eq. 5.23) with gravity compensation regulating the thesis arm to a set point",
        include_str!("../../scenarios/pd-regulation.toml"),
    ),
    (
        "adaptive-tracking-small",
        "thesis law tracking through a small payload drop 10 -> 7.5 kg at t = 1 s (Section 4.6.2, Figures 4.9-4.10)",
        include_str!("../../scenarios/adaptive-tracking-small.toml"),
    ),
    (
        "adaptive-tracking-medium",
        "thesis law tracking through a medium payload drop 10 -> 5 kg at t = 1 s (Section 4.6.2, Figures 4.7-4.8)",
        include_str!("../../scenarios/adaptive-tracking-medium.toml"),
    ),
    (
        "adaptive-tracking-large",
        "thesis law tracking through a large payload drop 10 -> 2.5 kg at t = 1 s (Section 4.6.2, Figures 4.11-4.12)",
        include_str!("../../scenarios/adaptive-tracking-large.toml"),
    ),
    (
        "adaptive-identification-small",
        "thesis law identifying a small step 5 -> 3.75 kg at t = 2 s (Section 4.6.3.1, Figures 4.15-4.16)",
        include_str!("../../scenarios/adaptive-identification-small.toml"),
    ),
    (
        "adaptive-identification-medium",
        "thesis law identifying a medium step 10 -> 5 kg at t = 2 s (Section 4.6.3.1, Figures 4.13-4.14)",
        include_str!("../../scenarios/adaptive-identification-medium.toml"),
    ),
    (
        "adaptive-identification-large",
        "thesis law identifying a large step 5 -> 10 kg at t = 2 s (Section 4.6.3.1, Figures 4.17-4.18)",
        include_str!("../../scenarios/adaptive-identification-large.toml"),
    ),
    (
        "adaptive-disturbance-small",
        "thesis law identifying 10 -> 5 kg with a small (1 %) disturbance (Section 4.6.3.2, Figures 4.19-4.20)",
        include_str!("../../scenarios/adaptive-disturbance-small.toml"),
    ),
    (
        "adaptive-disturbance-large",
        "thesis law identifying 10 -> 5 kg with a large (50 %) disturbance (Section 4.6.3.2, Figures 4.21-4.22)",
        include_str!("../../scenarios/adaptive-disturbance-large.toml"),
    ),
    (
        "adaptive-no-prior",
        "thesis law identifying every parameter with no a priori knowledge (Section 4.6.4, Figures 4.23-4.24)",
        include_str!("../../scenarios/adaptive-no-prior.toml"),
    ),
    (
        "adaptive-no-prior-disturbance",
        "the same with a 50 % disturbance (Section 4.6.4, Figures 4.25-4.26)",
        include_str!("../../scenarios/adaptive-no-prior-disturbance.toml"),
    ),
    (
        "adaptive-set-4.81",
        "thesis law on the larger arm of set 4.81, 15 -> 7 kg at t = 2 s (Section 4.6.5, Figures 4.27-4.28)",
        include_str!("../../scenarios/adaptive-set-4.81.toml"),
    ),
    (
        "pd-ls-large",
        "PD + thesis estimator after a large change, 15 -> 25 kg (Section 5.7.2, Figures 5.2-5.4)",
        include_str!("../../scenarios/pd-ls-large.toml"),
    ),
    (
        "pd-ls-very-large",
        "PD + thesis estimator after a very large change, 15 -> 30 kg from an 18 kg estimate (Section 5.7.3, Figures 5.5-5.7)",
        include_str!("../../scenarios/pd-ls-very-large.toml"),
    ),
    (
        "pd-ls-disturbance-medium",
        "PD + thesis estimator, 15 -> 25 kg with a 25 % disturbance (Section 5.7.4.2, Figures 5.8-5.10)",
        include_str!("../../scenarios/pd-ls-disturbance-medium.toml"),
    ),
    (
        "pd-ls-disturbance-large",
        "PD + thesis estimator, 15 -> 25 kg with a 50 % disturbance (Section 5.7.4.3, Figures 5.11-5.13)",
        include_str!("../../scenarios/pd-ls-disturbance-large.toml"),
    ),
];

/// The default of `sacm run`.
pub const DEFAULT_SCENARIO: &str = "switching-cycle";
/// The reference scenario of the simulator's speed (`sacm bench sim` and the criterion bench
/// `sim`): the thesis arm under computed torque, 1 kHz control, RK4 at 1 kHz.
pub const SIM_BENCH_SCENARIO: &str = "ct-tracking";
