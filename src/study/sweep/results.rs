//! A sweep's folder: `sweep.json` (the manifest), `cases/<id>.json` (one record per finished
//! case, written atomically), and the tables rebuilt from the records in case order:
//! `results.csv`, `points.csv` and `timing.csv`. The tables depend on the records alone, so
//! any thread count, a resumed run and merged shards give the same bytes.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Shard, Sweep};
use crate::error::{Error, Result};

/// One finished case.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CaseRecord {
    /// The sweep's fingerprint (a record of another sweep is refused).
    pub fingerprint: String,
    pub id: usize,
    pub point: usize,
    pub seed: u64,
    /// Parameter name and value, in parameter order.
    pub parameters: Vec<(String, serde_json::Value)>,
    /// `ok` or `failed`.
    pub status: String,
    pub error: Option<String>,
    pub wall_s: f64,
    /// `run`: of that, the time inside the simulation (`Sim::new` or `Sim::reset_with_seed`,
    /// and `Sim::run`).
    pub sim_s: Option<f64>,
    /// (metric index in `sweep.metrics`, column, value), in metric order.
    pub metrics: Vec<(usize, String, serde_json::Value)>,
    /// The experiment's full result (`run`: its `summary.json`), null if it failed before one.
    pub result: serde_json::Value,
}

/// The fields of a record the tables need (the result is skipped).
#[derive(Deserialize)]
struct RecordRow {
    fingerprint: String,
    id: usize,
    point: usize,
    seed: u64,
    parameters: Vec<(String, serde_json::Value)>,
    status: String,
    error: Option<String>,
    wall_s: f64,
    sim_s: Option<f64>,
    metrics: Vec<(usize, String, serde_json::Value)>,
}

pub fn cases_dir(dir: &Path) -> PathBuf {
    dir.join("cases")
}

pub fn record_path(dir: &Path, id: usize) -> PathBuf {
    cases_dir(dir).join(format!("{id:06}.json"))
}

/// The folder a case keeps its files in (`--keep telemetry|all`).
pub fn case_dir(dir: &Path, id: usize) -> PathBuf {
    cases_dir(dir).join(format!("{id:06}"))
}

/// Writes `bytes` to `path` through a temporary file and a rename: a reader (or a killed
/// writer) sees the whole file or none.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.flush()?;
        drop(f);
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

pub fn write_record(dir: &Path, r: &CaseRecord) -> Result<()> {
    let mut bytes = serde_json::to_vec(r).expect("json");
    bytes.push(b'\n');
    write_atomic(&record_path(dir, r.id), &bytes)
}

/// The case numbers that have a record in `dir` (left-over temporary files are removed).
pub fn finished(dir: &Path) -> Result<BTreeSet<usize>> {
    let cases = cases_dir(dir);
    let mut out = BTreeSet::new();
    let entries = match std::fs::read_dir(&cases) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(Error::io(&cases, e)),
    };
    for e in entries {
        let e = e.map_err(|e| Error::io(&cases, e))?;
        let name = e.file_name().to_string_lossy().to_string();
        if name.ends_with(".json.tmp") {
            let _ = std::fs::remove_file(e.path());
        } else if let Some(id) = name.strip_suffix(".json").and_then(|s| s.parse().ok()) {
            out.insert(id);
        }
    }
    Ok(out)
}

/// `sweep.json`: what the folder holds, byte-identical on every machine for the same sweep.
pub fn manifest(sweep: &Sweep, shard: Option<Shard>) -> serde_json::Value {
    let t = &sweep.file.sweep;
    serde_json::json!({
        "boomlab_version": env!("CARGO_PKG_VERSION"),
        "fingerprint": sweep.fingerprint,
        "name": t.name,
        "experiment": t.experiment.name(),
        "base_scene": sweep.base_name,
        "reduced": sweep.reduced,
        "points": sweep.design.n_points(),
        "seeds_per_point": t.seeds_per_point,
        "cases": sweep.n_cases(),
        "parameters": sweep.design.params().iter().map(|p| serde_json::json!({"name": p.name, "keys": p.keys})).collect::<Vec<_>>(),
        "metrics": t.metrics,
        "case_order": "case k is point k / seeds_per_point, repetition k % seeds_per_point; grid points in row-major order of the parameters as listed (the first varies slowest); random and lhs points 0..samples-1",
        "case_seed": if t.common_seeds {
            "mix(mix(sweep.seed) ^ r) >> 11 with r = k % seeds_per_point (common_seeds), mix = SplitMix64's output function"
        } else {
            "mix(mix(sweep.seed) ^ k) >> 11, mix = SplitMix64's output function"
        },
        "shard": shard.map(|s| serde_json::json!({"index": s.index, "count": s.count})),
        "file": sweep.file,
    })
}

fn manifest_bytes(m: &serde_json::Value) -> Vec<u8> {
    let mut b = serde_json::to_vec_pretty(m).expect("json");
    b.push(b'\n');
    b
}

/// A folder's `sweep.json`.
pub fn read_manifest(dir: &Path) -> Result<serde_json::Value> {
    let p = dir.join("sweep.json");
    let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
    serde_json::from_str(&text).map_err(|e| Error::Sweep {
        file: p.clone(),
        msg: format!("not a sweep manifest: {e}"),
    })
}

fn folder_err(dir: &Path, msg: String) -> Error {
    Error::Sweep {
        file: dir.to_path_buf(),
        msg,
    }
}

/// Makes `dir` the sweep's folder: a new (or empty) folder gets the manifest; one with a
/// manifest must be of the same sweep and shard (its finished cases are then kept).
pub fn open_folder(dir: &Path, sweep: &Sweep, shard: Option<Shard>) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(folder_err(dir, "is a file, not a folder".into()));
    }
    let want = manifest(sweep, shard);
    if dir.join("sweep.json").exists() {
        let have = read_manifest(dir)?;
        if have["fingerprint"] != want["fingerprint"] {
            return Err(folder_err(
                dir,
                format!(
                    "holds the results of another sweep (`{}`, fingerprint {}, boomlab {}; this one is `{}`, {}, boomlab {}): the sweep file, its base scene or the version differ; use another --out",
                    have["name"].as_str().unwrap_or("?"),
                    have["fingerprint"].as_str().unwrap_or("?"),
                    have["boomlab_version"].as_str().unwrap_or("?"),
                    sweep.file.sweep.name,
                    sweep.fingerprint,
                    env!("CARGO_PKG_VERSION")
                ),
            ));
        }
        if have["shard"] != want["shard"] {
            return Err(folder_err(
                dir,
                format!(
                    "holds shard {} of this sweep, not {}: use another --out",
                    shard_text(&have["shard"]),
                    shard_text(&want["shard"])
                ),
            ));
        }
        return Ok(());
    }
    if has_entries(dir)? {
        return Err(folder_err(
            dir,
            "is not empty and has no sweep.json (not a sweep's folder): use another --out".into(),
        ));
    }
    std::fs::create_dir_all(cases_dir(dir)).map_err(|e| Error::io(dir, e))?;
    write_atomic(&dir.join("sweep.json"), &manifest_bytes(&want))
}

/// The parameter names a manifest lists, in order.
pub fn manifest_params(m: &serde_json::Value) -> Vec<String> {
    m["parameters"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|p| p["name"].as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default()
}

/// Whether `dir` is a folder with anything in it.
fn has_entries(dir: &Path) -> Result<bool> {
    if !dir.is_dir() {
        return Ok(false);
    }
    Ok(std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .next()
        .is_some())
}

fn shard_text(v: &serde_json::Value) -> String {
    match (v["index"].as_u64(), v["count"].as_u64()) {
        (Some(i), Some(n)) => format!("{i}/{n}"),
        _ => "none (the whole sweep)".into(),
    }
}

/// A table cell: numbers as JSON writes them (shortest round trip), strings as they are,
/// null as empty, anything else as JSON.
fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn num(x: f64) -> String {
    if x.is_finite() {
        serde_json::to_string(&x).expect("json")
    } else {
        String::new()
    }
}

/// A metric value as a number for the statistics (booleans as 1 and 0).
fn as_number(v: &serde_json::Value) -> Option<f64> {
    match v {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
        _ => None,
    }
}

/// A record's identity: the sweep's fingerprint and the case number it claims.
trait Identified {
    fn identity(&self) -> (&str, usize);
}

impl Identified for RecordRow {
    fn identity(&self) -> (&str, usize) {
        (&self.fingerprint, self.id)
    }
}

impl Identified for CaseRecord {
    fn identity(&self) -> (&str, usize) {
        (&self.fingerprint, self.id)
    }
}

/// Reads case `id`'s record in `dir`, refusing one of another sweep or case.
fn read_checked<T: serde::de::DeserializeOwned + Identified>(
    dir: &Path,
    id: usize,
    fingerprint: &str,
) -> Result<T> {
    let p = record_path(dir, id);
    let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
    let r: T = serde_json::from_str(&text).map_err(|e| Error::Sweep {
        file: p.clone(),
        msg: format!("not a case record: {e}"),
    })?;
    let (fp, rid) = r.identity();
    if fp != fingerprint || rid != id {
        return Err(Error::Sweep {
            file: p,
            msg: format!("is case {rid} of sweep {fp}, not case {id} of {fingerprint}"),
        });
    }
    Ok(r)
}

fn read_row(dir: &Path, id: usize, fingerprint: &str) -> Result<RecordRow> {
    read_checked(dir, id, fingerprint)
}

/// Case `id`'s whole record (its result included) in `dir`, checked to be of the sweep with
/// `fingerprint`.
pub fn read_record(dir: &Path, id: usize, fingerprint: &str) -> Result<CaseRecord> {
    read_checked(dir, id, fingerprint)
}

/// Student's t quantile t(0.975, n − 1) for the 95 % interval of a mean of n values.
fn t975(n: usize) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    StudentsT::new(0.0, 1.0, (n - 1) as f64)
        .expect("n ≥ 2")
        .inverse_cdf(0.975)
}

/// Mean, sample standard deviation, min, max and the 95 % interval of the mean.
fn stats(x: &[f64]) -> [String; 6] {
    let n = x.len();
    if n == 0 {
        return Default::default();
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if n == 1 {
        return [
            num(mean),
            String::new(),
            num(lo),
            num(hi),
            String::new(),
            String::new(),
        ];
    }
    let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let half = t975(n) * sd / (n as f64).sqrt();
    [
        num(mean),
        num(sd),
        num(lo),
        num(hi),
        num(mean - half),
        num(mean + half),
    ]
}

fn csv_err(path: &Path, e: csv::Error) -> Error {
    match e.into_kind() {
        csv::ErrorKind::Io(io) => Error::io(path, io),
        other => Error::io(path, std::io::Error::other(format!("{other:?}"))),
    }
}

/// Rebuilds `results.csv`, `points.csv` and `timing.csv` in `dir` from the records of `ids`
/// (those missing are left out: an interrupted sweep's tables hold what finished).
pub fn write_tables(
    dir: &Path,
    ids: &[usize],
    fingerprint: &str,
    param_names: &[String],
) -> Result<()> {
    let present = finished(dir)?;
    let ids: Vec<usize> = ids
        .iter()
        .copied()
        .filter(|k| present.contains(k))
        .collect();
    // Pass 1: the metric columns (every column any case produced, in metric order then name)
    // and which of them hold numbers.
    let mut columns: BTreeSet<(usize, String)> = BTreeSet::new();
    let mut numeric: BTreeSet<String> = BTreeSet::new();
    for &id in &ids {
        let r = read_row(dir, id, fingerprint)?;
        for (i, c, v) in r.metrics {
            if as_number(&v).is_some() {
                numeric.insert(c.clone());
            }
            columns.insert((i, c));
        }
    }
    let columns: Vec<String> = columns.into_iter().map(|(_, c)| c).collect();
    let stat_cols: Vec<&String> = columns.iter().filter(|c| numeric.contains(*c)).collect();

    // Each table is written beside its final name and renamed over it, so that a full disk
    // leaves the last complete tables (and the records) as they were.
    let results_path = dir.join("results.csv.tmp");
    let points_path = dir.join("points.csv.tmp");
    let timing_path = dir.join("timing.csv.tmp");
    let mut results =
        csv::Writer::from_path(&results_path).map_err(|e| csv_err(&results_path, e))?;
    let mut points = csv::Writer::from_path(&points_path).map_err(|e| csv_err(&points_path, e))?;
    let mut timing = csv::Writer::from_path(&timing_path).map_err(|e| csv_err(&timing_path, e))?;
    let mut head: Vec<String> = vec!["id".into(), "point".into(), "seed".into()];
    head.extend(param_names.iter().cloned());
    head.extend(columns.iter().cloned());
    head.extend(["status".into(), "error".into()]);
    results
        .write_record(&head)
        .map_err(|e| csv_err(&results_path, e))?;
    let mut phead: Vec<String> = vec!["point".into()];
    phead.extend(param_names.iter().cloned());
    phead.extend(["cases".into(), "ok".into()]);
    for c in &stat_cols {
        for s in ["mean", "sd", "min", "max", "ci95_lo", "ci95_hi"] {
            phead.push(format!("{c}.{s}"));
        }
    }
    points
        .write_record(&phead)
        .map_err(|e| csv_err(&points_path, e))?;
    timing
        .write_record(["id", "wall_s", "sim_s"])
        .map_err(|e| csv_err(&timing_path, e))?;

    // Pass 2: the rows, and each point's statistics once its cases are read (a point's cases
    // are consecutive in case order).
    struct Acc {
        point: usize,
        params: Vec<String>,
        cases: usize,
        ok: usize,
        values: BTreeMap<String, Vec<f64>>,
    }
    let flush = |acc: &Acc, points: &mut csv::Writer<std::fs::File>| -> Result<()> {
        let mut row = vec![acc.point.to_string()];
        row.extend(acc.params.iter().cloned());
        row.extend([acc.cases.to_string(), acc.ok.to_string()]);
        for c in &stat_cols {
            row.extend(stats(acc.values.get(*c).map_or(&[][..], |v| &v[..])));
        }
        points
            .write_record(&row)
            .map_err(|e| csv_err(&points_path, e))
    };
    let mut acc: Option<Acc> = None;
    for &id in &ids {
        let r = read_row(dir, id, fingerprint)?;
        let params: Vec<String> = r.parameters.iter().map(|(_, v)| cell(v)).collect();
        let by_col: BTreeMap<&str, &serde_json::Value> =
            r.metrics.iter().map(|(_, c, v)| (c.as_str(), v)).collect();
        let mut row = vec![r.id.to_string(), r.point.to_string(), r.seed.to_string()];
        row.extend(params.iter().cloned());
        for c in &columns {
            row.push(by_col.get(c.as_str()).map_or(String::new(), |v| cell(v)));
        }
        row.extend([r.status.clone(), r.error.clone().unwrap_or_default()]);
        results
            .write_record(&row)
            .map_err(|e| csv_err(&results_path, e))?;
        timing
            .write_record([
                r.id.to_string(),
                num(r.wall_s),
                r.sim_s.map_or(String::new(), num),
            ])
            .map_err(|e| csv_err(&timing_path, e))?;
        if acc.as_ref().is_some_and(|a| a.point != r.point) {
            flush(acc.as_ref().expect("checked"), &mut points)?;
            acc = None;
        }
        let a = acc.get_or_insert_with(|| Acc {
            point: r.point,
            params,
            cases: 0,
            ok: 0,
            values: BTreeMap::new(),
        });
        a.cases += 1;
        if r.status == "ok" {
            a.ok += 1;
            for c in &stat_cols {
                if let Some(x) = by_col.get(c.as_str()).and_then(|v| as_number(v)) {
                    a.values.entry((*c).clone()).or_default().push(x);
                }
            }
        }
    }
    if let Some(a) = &acc {
        flush(a, &mut points)?;
    }
    results.flush().map_err(|e| Error::io(&results_path, e))?;
    points.flush().map_err(|e| Error::io(&points_path, e))?;
    timing.flush().map_err(|e| Error::io(&timing_path, e))?;
    drop((results, points, timing));
    for name in ["results.csv", "points.csv", "timing.csv"] {
        let tmp = dir.join(format!("{name}.tmp"));
        std::fs::rename(&tmp, dir.join(name)).map_err(|e| Error::io(&tmp, e))?;
    }
    Ok(())
}

/// `boomlab sweep merge`: the shard folders' records into `out`, checked to be of one sweep,
/// version and shard count, with every case exactly once; then the tables. Returns the case
/// count.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<usize> {
    if dirs.is_empty() {
        return Err(folder_err(
            out,
            "merge: give the shard folders to merge".into(),
        ));
    }
    let mut first: Option<(PathBuf, serde_json::Value)> = None;
    let mut counts = BTreeSet::new();
    for d in dirs {
        if d == out {
            return Err(folder_err(d, "is both a shard to merge and --out".into()));
        }
        if !d.join("sweep.json").exists() {
            return Err(folder_err(
                d,
                "is not a sweep's folder (no sweep.json)".into(),
            ));
        }
        let m = read_manifest(d)?;
        counts.insert(m["shard"]["count"].as_u64().unwrap_or(1));
        match &first {
            None => first = Some((d.clone(), m)),
            Some((d0, m0)) => {
                for (field, what) in [
                    (
                        "fingerprint",
                        "another sweep (the sweep file or base scene differ)",
                    ),
                    ("boomlab_version", "another boomlab version"),
                ] {
                    if m[field] != m0[field] {
                        return Err(folder_err(
                            d,
                            format!(
                                "is from {what} than {}: {field} {} against {}",
                                d0.display(),
                                m[field],
                                m0[field]
                            ),
                        ));
                    }
                }
            }
        }
    }
    let (_, m0) = first.expect("at least one");
    if counts.len() > 1 {
        return Err(folder_err(
            out,
            format!(
                "merge: the shards were cut with different counts ({})",
                counts
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    let fingerprint = m0["fingerprint"].as_str().unwrap_or_default().to_string();
    let n = m0["cases"].as_u64().unwrap_or(0) as usize;
    // Every case exactly once.
    let mut owner: BTreeMap<usize, &PathBuf> = BTreeMap::new();
    for d in dirs {
        for id in finished(d)? {
            if id >= n {
                return Err(folder_err(
                    d,
                    format!("holds case {id}, beyond the sweep's {n} cases"),
                ));
            }
            if let Some(other) = owner.insert(id, d) {
                return Err(folder_err(
                    d,
                    format!(
                        "case {id} is also in {}: every case must be in one shard",
                        other.display()
                    ),
                ));
            }
        }
    }
    let missing: Vec<usize> = (0..n).filter(|k| !owner.contains_key(k)).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(8).map(|k| k.to_string()).collect();
        return Err(folder_err(
            out,
            format!(
                "merge: {} of {n} cases are missing ({}{}): finish their shards first (rerun the same sweep command on each)",
                missing.len(),
                shown.join(", "),
                if missing.len() > 8 { ", …" } else { "" }
            ),
        ));
    }
    let mut want = m0.clone();
    want["shard"] = serde_json::Value::Null;
    if out.join("sweep.json").exists() {
        let have = read_manifest(out)?;
        if have["fingerprint"] != want["fingerprint"] {
            return Err(folder_err(
                out,
                "holds the results of another sweep: use another --out".into(),
            ));
        }
    } else if !dirs.iter().any(|d| d.parent() == Some(out)) && has_entries(out)? {
        // (The shards' parent folder, as `--emit slurm` lays them out, is welcome.)
        return Err(folder_err(
            out,
            "is not empty, has no sweep.json and holds none of the shards: use another --out"
                .into(),
        ));
    }
    std::fs::create_dir_all(cases_dir(out)).map_err(|e| Error::io(out, e))?;
    write_atomic(&out.join("sweep.json"), &manifest_bytes(&want))?;
    for (&id, d) in &owner {
        let src = record_path(d, id);
        let dst = record_path(out, id);
        link_or_copy(&src, &dst)?;
        let kept = case_dir(d, id);
        if kept.is_dir() {
            let to = case_dir(out, id);
            std::fs::create_dir_all(&to).map_err(|e| Error::io(&to, e))?;
            for e in std::fs::read_dir(&kept).map_err(|e| Error::io(&kept, e))? {
                let e = e.map_err(|e| Error::io(&kept, e))?;
                link_or_copy(&e.path(), &to.join(e.file_name()))?;
            }
        }
    }
    let params = manifest_params(&m0);
    let ids: Vec<usize> = (0..n).collect();
    write_tables(out, &ids, &fingerprint, &params)?;
    Ok(n)
}

/// A hard link where the file system allows it, else a copy (a file already there is replaced).
fn link_or_copy(src: &Path, dst: &Path) -> Result<()> {
    if dst.exists() {
        std::fs::remove_file(dst).map_err(|e| Error::io(dst, e))?;
    }
    if std::fs::hard_link(src, dst).is_ok() {
        return Ok(());
    }
    std::fs::copy(src, dst)
        .map(|_| ())
        .map_err(|e| Error::io(dst, e))
}
