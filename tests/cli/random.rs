//! `vibroimpact random` through the binary: bad input refused by name (exit 2, nothing
//! written), and one short impacting run whose JSON holds the documented statistics and whose
//! text and JSON agree.

use crate::support::cli;

use cli::{assert_rejected, run, s, temp_dir, write};

#[test]
fn random_bad_input_is_refused_by_name() {
    let d = temp_dir("random-bad");
    let csv = d.join("h.csv");
    let c = csv.to_string_lossy().into_owned();
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            s(&["random", "--band", "0.2,8", "--rms", "-1", "--csv", &c]),
            vec!["spectrum.rms"],
        ),
        (
            s(&["random", "--band", "8,0.2", "--rms", "1", "--csv", &c]),
            vec!["spectrum.hi"],
        ),
        (
            s(&["random", "--band", "0.2", "--rms", "1", "--csv", &c]),
            vec!["--band"],
        ),
        (
            s(&["random", "--band", "0.2,8", "--csv", &c]),
            vec!["--rms"],
        ),
        (s(&["random", "--rms", "1", "--csv", &c]), vec!["--band"]),
        (
            s(&[
                "random",
                "--band",
                "0.2,8",
                "--rms",
                "0.01",
                "--batch-factor",
                "0.5",
                "--csv",
                &c,
            ]),
            vec!["batch_factor"],
        ),
        (
            s(&[
                "random",
                "--band",
                "0.2,8",
                "--rms",
                "0.01",
                "--points-per-period",
                "2",
            ]),
            vec!["points_per_period"],
        ),
    ];
    for (args, expect) in cases {
        assert_rejected(&args, &expect, &[csv.as_path()]);
    }
    // Load magnitudes beyond the physical range (the squares of the response overflowed: an
    // RMS interval [0, inf], lag-1 NaN and a work-rate [-inf, inf] printed with exit 0).
    assert_rejected(
        &s(&["random", "--band", "0.2,8", "--rms", "1e150", "--csv", &c]),
        &["spectrum.rms", "1e150", "(0, 1e6]"],
        &[csv.as_path()],
    );
    let huge = write(&d, "huge.txt", "0.5 1e300\n2 1e300\n");
    assert_rejected(
        &s(&["random", "--spectrum-file", &huge, "--csv", &c]),
        &["spectrum.density[0]", "1e300", "[0, 1e16]"],
        &[csv.as_path()],
    );
    let loud = write(&d, "loud.txt", "0.5 1e15\n0.6 1e15\n2 1e15\n");
    assert_rejected(
        &s(&["random", "--spectrum-file", &loud, "--csv", &c]),
        &["spectrum.density", "RMS sqrt(int S) = 3.87", "at most 1e6"],
        &[csv.as_path()],
    );
    let bad_line = write(&d, "bad.txt", "0.1 1e-6\n0.5 x\n");
    assert_rejected(
        &s(&["random", "--spectrum-file", &bad_line]),
        &["spectrum.file", "line 2"],
        &[],
    );
    let decreasing = write(&d, "dec.txt", "# omega S\n1.0 1e-6\n0.5 1e-6\n");
    assert_rejected(
        &s(&["random", "--spectrum-file", &decreasing]),
        &["spectrum.omega[1]"],
        &[],
    );
}

#[test]
fn random_json_holds_the_statistics() {
    let d = temp_dir("random-json");
    let spec = write(&d, "s.txt", "0.2 1e-5\n8.0 1e-5\n");
    let csv = d.join("h.csv");
    let o = run(&s(&[
        "random",
        "--spectrum-file",
        &spec,
        "--seed",
        "3",
        "--batch-factor",
        "5",
        "--csv",
        &csv.to_string_lossy(),
        "--json",
    ]));
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "seed",
        "load_variance",
        "sample_step",
        "correlation_time",
        "batch_length",
        "rms",
        "linear_rms_contact",
        "faces",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    // The table's integral: 7.8 * 1e-5.
    assert!((v["load_variance"].as_f64().unwrap() / 7.8e-5 - 1.0).abs() < 1e-12);
    let faces = v["faces"].as_array().unwrap();
    assert_eq!(faces.len(), 2);
    for f in faces {
        let n = f["impacts"].as_u64().unwrap();
        assert!(n > 0, "this load impacts");
        let counts: u64 = f["impact_velocity"]["counts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_u64().unwrap())
            .sum();
        assert_eq!(counts, n, "every impact in the velocity histogram");
        let w = &f["work_rate"];
        assert!(w["lo"].as_f64().unwrap() <= w["mean"].as_f64().unwrap());
        assert!(w["mean"].as_f64().unwrap() <= w["hi"].as_f64().unwrap());
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("site,quantity,lo,hi,count\n"));
    assert_eq!(text.lines().count(), 1 + 2 * 2 * 30);
}

#[test]
fn random_svg_writes_the_three_figures_and_json_the_psd() {
    let d = temp_dir("random-svg");
    let prefix = d.join("r");
    let o = run(&s(&[
        "random",
        "--band",
        "0.2,8",
        "--rms",
        "0.015",
        "--seed",
        "3",
        "--batch-factor",
        "5",
        "--svg",
        &prefix.to_string_lossy(),
        "--quiet",
        "--json",
    ]));
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for f in ["r-impacts.svg", "r-forces.svg", "r-psd.svg"] {
        let t = std::fs::read_to_string(d.join(f)).unwrap();
        assert!(t.starts_with("<svg"), "{f}");
    }
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let psd = &v["psd"];
    let (f, pw) = (
        psd["frequency"].as_array().unwrap(),
        psd["power"].as_array().unwrap(),
    );
    assert_eq!(f.len(), pw.len());
    assert!(f.len() <= 400 && f.len() > 10);
    // Parseval: the batch-averaged periodogram integrates to the mean square of the windowed,
    // mean-removed batches, another estimate of the contact node's mean square from the same
    // run (Hann-weighted): inside the run's 95 % interval of the mean square (measured: 0.939
    // of RMS^2, the interval [0.79, 1.21] of it).
    let c = v["contact_dof"].as_u64().unwrap() as usize;
    let (lo, hi) = (
        v["rms"][c]["lo"].as_f64().unwrap(),
        v["rms"][c]["hi"].as_f64().unwrap(),
    );
    let integ = psd["integrated"].as_f64().unwrap();
    assert!(
        lo * lo <= integ && integ <= hi * hi,
        "{integ} not in [{}, {}]",
        lo * lo,
        hi * hi
    );
}
