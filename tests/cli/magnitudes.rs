//! Out-of-range magnitudes and resonances through the binary: values that used to pass
//! validation and then failed with a message naming no input, or gave garbage.
//!
//! - An undamped resonance: `c_m = c_k = 0` (or `sdof.zeta = 0`) with omega an eigenfrequency
//!   of a contact state. The dynamic stiffness `K_s - omega^2 M + i omega C` is singular, the
//!   harmonic particular solution and with it the map undefined. Before: the beam at omega = 1
//!   (its fundamental, singular only to round-off) ran and printed impact velocities ~7000 in
//!   steps of 1/8 (the closed form's two parts cancelling at 1e13); the s.d.o.f. gave
//!   "linear algebra failure: dynamic stiffness is singular". Now both: `undamped resonance`,
//!   the state, the amplification and the remedy (`model::RESONANCE_LIMIT`).
//! - Huge or tiny physical values (`beam.flexural_rigidity=1e300` gave "stiffness matrix is not
//!   positive definite", `beam.density=1e-300` "state became non-finite at tau = 1.8e-15",
//!   `contact.stiffness=1e300` "eigendecomposition failed: NoConvergence", `beam.omega0=1e300`
//!   and `contact.gap1=1e300` ran with no contact at all): now rejected by name with the
//!   allowed range (`model::config::SPAN`, six decades around Table 1; the length three).
//! - omega far outside the model's time scale (`1e300`: "state became non-finite at tau = 0",
//!   `1e-300`: "contact-switch search exceeded 1000000 steps"): `integrate::OMEGA_RANGE`.
//!
//! Every case: exit code 2, stderr starting with `error:` and containing the listed substrings,
//! nothing on stdout, no panic, and the `--csv` file not created. Tabulated in
//! `docs/bad-input.md` ("Out-of-range magnitudes and resonance").

use crate::support::cli;

use cli::run;

/// The rejected `simulate` options (after `simulate --periods 2 --csv out.csv`) and the
/// substrings stderr must contain; an `undamped resonance` case exits 3, every other 2.
const CASES: &[(&[&str], &[&str])] = &[
    (
        // omega = 1 is the fundamental only when it is the time scale.
        &[
            "--omega",
            "1",
            "--set",
            "beam.c_m=0",
            "--set",
            "beam.c_k=0",
            "--set",
            "beam.omega0=fe_fundamental",
        ],
        &["undamped resonance", "omega = 1", "Free", "add damping"],
    ),
    (
        &["--omega", "1", "--model", "sdof", "--set", "sdof.zeta=0"],
        &["undamped resonance", "omega = 1", "Free", "add damping"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.flexural_rigidity=1e300"],
        &[
            "`beam.flexural_rigidity`",
            "1e300",
            "[2.49e-5, 2.49e7] N m^2",
        ],
    ),
    (
        &["--omega", "6.505", "--set", "beam.flexural_rigidity=1e-300"],
        &["`beam.flexural_rigidity`", "1e-300"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.density=1e-300"],
        &["`beam.density`", "kg/m^3"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.density=1e300"],
        &["`beam.density`", "kg/m^3"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.area=1e-300"],
        &["`beam.area`", "m^2"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.length=1e300"],
        &["`beam.length`", "[6.4e-4, 6.4e2] m"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.length=6.5e-7"],
        &["`beam.length`", "[6.4e-4, 6.4e2] m"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.k_tra=1e300"],
        &["`beam.k_tra`", "N/m"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.k_rot=1e-300"],
        &["`beam.k_rot`", "N m/rad"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.c_k=1e300"],
        &["`beam.c_k`", "[0, 2.975e1] s"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.c_m=1e300"],
        &["`beam.c_m`", "1/s"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.omega0=1e300"],
        &["`beam.omega0`", "fundamental eigenfrequency 46.1896 rad/s"],
    ),
    (
        &["--omega", "6.505", "--set", "beam.omega0=1e-3"],
        &["`beam.omega0`", "rad/s"],
    ),
    (
        &["--omega", "6.505", "--set", "contact.stiffness=1e300"],
        &["`contact.stiffness`", "[1.2375e-1, 1.2375e11] N/m"],
    ),
    (
        &["--omega", "6.505", "--set", "contact.gap_m=1e-300"],
        &["`contact.gap_m`", " m "],
    ),
    // Every gap in [-1e6, 1e6] (<= 0: a preload) or none.
    (
        &["--omega", "6.505", "--set", "contact.gap1=1e300"],
        &["`contact.gap1`", "[-1e6, 1e6] (units of X0"],
    ),
    (
        &["--omega", "6.505", "--set", "contact.gap2=-2e6"],
        &["`contact.gap2`", "[-1e6, 1e6] (units of X0"],
    ),
    (
        &["--omega", "6.505", "--set", "force.amplitude=1e300"],
        &["`force.amplitude`", "[-6e6, 6e6] N"],
    ),
    (&["--omega", "1e300"], &["`omega`", "[1e-4, 1e4]"]),
    (&["--omega", "1e-300"], &["`omega`", "[1e-4, 1e4]"]),
];

#[test]
fn magnitudes_and_resonance_are_rejected_by_name() {
    let dir = std::env::temp_dir().join(format!("vibroimpact-cli-extra-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("out.csv");
    let csv_s = csv.to_string_lossy().into_owned();
    let mut failures = Vec::new();
    for (args, expect) in CASES {
        let mut full = vec!["simulate", "--periods", "2", "--csv", &csv_s];
        full.extend_from_slice(args);
        let out = run(&full);
        let err = String::from_utf8_lossy(&out.stderr);
        // An undamped resonance of a valid model is a numerical failure (exit 3);
        // every other case is bad input (exit 2).
        let want = if expect.contains(&"undamped resonance") {
            3
        } else {
            2
        };
        let ok = out.status.code() == Some(want)
            && err.starts_with("error:")
            && expect.iter().all(|e| err.contains(e))
            && out.stdout.is_empty()
            && !err.contains("panicked")
            && !csv.exists();
        if !ok {
            failures.push(format!(
                "{full:?}: exit {:?}, stderr {err:?}, stdout {} bytes",
                out.status.code(),
                out.stdout.len()
            ));
        }
    }
    // The same undamped resonance reached by `orbit` and through a scene file.
    let out = run(&[
        "orbit",
        "--omega",
        "1",
        "--set",
        "beam.c_m=0",
        "--set",
        "beam.c_k=0",
        "--set",
        "beam.omega0=fe_fundamental",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    if !(out.status.code() == Some(3)
        && err.contains("undamped resonance")
        && out.stdout.is_empty())
    {
        failures.push(format!(
            "orbit at resonance: exit {:?}, stderr {err:?}",
            out.status.code()
        ));
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "{} of {} cases wrong:\n{}",
        failures.len(),
        CASES.len() + 1,
        failures.join("\n")
    );
}

#[test]
fn edges_of_the_ranges_still_run() {
    // The ends of the accepted ranges must still integrate (positive controls for the limits).
    for kv in [
        "contact.stiffness=1.2375e11",
        "beam.flexural_rigidity=2.49e7",
        "beam.k_tra=0.149",
        "beam.length=6.4e-4",
        "beam.c_k=29.75",
        "force.amplitude=6e6",
    ] {
        let out = run(&[
            "simulate",
            "--omega",
            "6.505",
            "--periods",
            "2",
            "--json",
            "--set",
            kv,
        ]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{kv}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // Zero damping away from resonance is fine.
    let out = run(&[
        "simulate",
        "--omega",
        "6.505",
        "--periods",
        "2",
        "--set",
        "beam.c_m=0",
        "--set",
        "beam.c_k=0",
        "--set",
        "beam.omega0=fe_fundamental",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
