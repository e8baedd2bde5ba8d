//! `boomlab sysid`.

use std::process::ExitCode;

use boomlab::experiments::sysid::{identification_json, sysid};
use boomlab::experiments::toolkit::wire::Identification;
use boomlab::Error;

use super::{print_json, source_or, RecordArgs};

pub fn run(a: RecordArgs) -> Result<ExitCode, Error> {
    let src = source_or(&a.scene, "linear_wire_sysid.toml")?;
    let id = sysid(&src, &a.common.sets)?;
    if a.common.json {
        print_json(&identification_json(&id));
    } else {
        print_identification(&id);
    }
    Ok(ExitCode::SUCCESS)
}

fn print_identification(id: &Identification) {
    println!(
        "ARX(4, 4, 1) at Ts = {} s from {} samples ({} for estimation, the rest for validation)",
        id.arx.ts, id.samples, id.estimation_samples
    );
    let a: Vec<String> = id.arx.a.iter().map(|v| format!("{v:+.5}")).collect();
    let b: Vec<String> = id.arx.b.iter().map(|v| format!("{v:+.6}")).collect();
    println!(
        "A(q) = 1 {}",
        a.iter()
            .enumerate()
            .map(|(i, v)| format!("{v} q^-{}", i + 1))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "B(q) = {}",
        b.iter()
            .enumerate()
            .map(|(i, v)| format!("{v} q^-{}", i + id.arx.nk))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "validation best fit: {:.2} % (paper: 92.8 %)",
        id.fit_percent
    );
    let worst = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let flag = |v: f64| if v < id.bound_99 { "inside" } else { "OUTSIDE" };
    let (ra, rc) = (
        worst(&id.residual_autocorr),
        worst(&id.residual_input_xcorr),
    );
    println!(
        "residuals: |autocorrelation| max {ra:.3} ({}), |cross-correlation with u| max {rc:.3} ({}), 99 % bound {:.3}",
        flag(ra),
        flag(rc),
        id.bound_99
    );
}
