//! `boomlab tune-zn`.

use std::process::ExitCode;

use boomlab::experiments::tune_zn::{paper_adjustment, pid_row, tune_zn};
use boomlab::Error;

use super::{print_json, source_or, RecordArgs};

pub fn run(a: RecordArgs) -> Result<ExitCode, Error> {
    let src = source_or(&a.scene, "linear_wire_sysid.toml")?;
    let r = tune_zn(&src, &a.common.sets)?;
    if a.common.json {
        print_json(&serde_json::to_value(&r).expect("json"));
        return Ok(ExitCode::SUCCESS);
    }
    let (m, d) = (&r.model, &r.drive);
    println!("ultimate gain and period (P control on the wire reading, gains in 1/m):");
    println!("  ARX model:       Kcr {:.3}  Tcr {:.4} s", m.kcr, m.tcr_s);
    println!("  simulated drive: Kcr {:.3}  Tcr {:.4} s", d.kcr, d.tcr_s);
    println!("  (paper: Kcr 0.46, Tcr 7.1481, in its own units)");
    for (name, a) in &r.closed_loop {
        println!(
            "closed loop ({name}, scenes/linear_wire_pid_{name}.toml): ARX model against the drive: fit {:.2} % (paper: 98 %); mean error over the last 10 %: {:+.4} mm",
            a.fit_percent,
            a.mean_error_last_10pc_m * 1e3
        );
    }
    let (ki_scale, kd_scale) = paper_adjustment();
    let pid = pid_row(m.kcr, m.tcr_s);
    println!(
        "adjusted PID from the ARX model (Ki x{ki_scale:.4}, Kd x{kd_scale:.4}, the paper's Table 2 step set against its ZN values): Kp {:.3}, Ki {:.2}, Kd {:.4}",
        pid.kp,
        ki_scale * pid.ki,
        kd_scale * pid.kd
    );
    for (label, u) in [("ARX model", m), ("simulated drive", d)] {
        println!("Table 1 gains from the {label}:");
        println!(
            "  {:<4} {:>10} {:>10} {:>10} {:>10} {:>10}",
            "", "Kp", "Ti s", "Td s", "Ki", "Kd"
        );
        for g in &u.gains {
            let (ti, td) = (g.ti_s.unwrap_or(f64::NAN), g.td_s.unwrap_or(f64::NAN));
            println!(
                "  {:<4} {:>10.4} {ti:>10.4} {td:>10.4} {:>10.4} {:>10.4}",
                g.controller, g.kp, g.ki, g.kd
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
