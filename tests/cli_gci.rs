//! `penfit sph gci`: the discretisation error of a simulated number from
//! three spacings, on the convergence study of docs/sph.md.

mod common;

use common::penfit;

fn gci(spacings: &str, values: &str) -> std::process::Output {
    penfit()
        .args(["sph", "gci", "--spacings", spacings, "--values", values])
        .output()
        .unwrap()
}

#[test]
fn the_documented_convergence_studies_give_their_order_and_index() {
    // docs/sph.md: the flat 1 km/s shot with the nose's radius, and with the
    // radius less one spacing.
    for (values, lines) in [
        (
            "21.00,18.44,14.62mm",
            [
                "observed order     0.577",
                "extrapolated       26.2013 mm",
                "GCI (fine)         30.96%",
            ],
        ),
        (
            "23.54,23.05,22.06mm",
            [
                "observed order     1.015",
                "extrapolated       24.0202 mm",
                "GCI (fine)         2.55%",
            ],
        ),
    ] {
        let out = gci("0.2,0.4,0.8mm", values);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout);
        for line in lines {
            assert!(text.contains(line), "{line} not in\n{text}");
        }
    }
}

#[test]
fn values_that_give_no_index_are_refused_with_the_flag() {
    for (spacings, values, message) in [
        (
            "0.2,0.4,0.8mm",
            "22.06,23.05,23.54mm",
            "--values 22.06,23.05,23.54mm: the differences do not shrink",
        ),
        (
            "0.8,0.4,0.2mm",
            "1,2,3mm",
            "--spacings 0.8,0.4,0.2mm: expected three spacings from fine to coarse",
        ),
        (
            "0.2,0.4mm",
            "1,2,3mm",
            "--spacings: expected three values, fine to coarse, got 2",
        ),
        (
            "0.2,0.4,0.8mm",
            "1,1,3mm",
            "--values 1,1,3mm: two successive values are equal",
        ),
        (
            "0.2,0.4,0.8mm",
            "1,2,3kg",
            "--values: 'kg' is not a unit of length or time",
        ),
    ] {
        let out = gci(spacings, values);
        assert_eq!(out.status.code(), Some(2), "{values}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{values}: {err}");
    }
}
