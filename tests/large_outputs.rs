//! Large outputs (issue 9, item 17), through the binary: `analyse` streams
//! its report in every format, so 50,000 poses (140 MB of pretty JSON) run
//! in a few tens of MB (350 MB when the report was built in memory); the CSV and JSON Lines formats carry the same poses
//! as the JSON report; `--threads N` changes no byte of any output.
//!
//! One test in this file on purpose: the peak memory is read with
//! getrusage(RUSAGE_CHILDREN), the largest of every child this process has
//! waited for, so no other test may start children here.

mod common;
use common::{manifest, run};

/// Largest resident set of the waited-for children so far, bytes.
#[cfg(target_os = "linux")]
fn children_peak_rss() -> u64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage writes into the struct it is given
    let rc = unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    assert_eq!(rc, 0);
    // kilobytes on Linux
    u.ru_maxrss as u64 * 1024
}

#[test]
fn analyse_streams_every_format_in_bounded_memory() {
    let dir = tempfile::TempDir::new().unwrap();
    let design = manifest("designs/prototype-mm.json");
    let design = design.to_str().unwrap();
    // 50,000 positions on a grid through the workspace (some outside the
    // SEW, some near the exit points' plane)
    let n = 50_000;
    let mut text = String::from("{\"unit\": \"mm\", \"points\": [");
    for i in 0..n {
        let (a, b, c) = ((i % 100) as f64, ((i / 100) % 40) as f64, (i / 4000) as f64);
        let sep = if i == 0 { "" } else { "," };
        text.push_str(&format!(
            "{sep}[{},{},{}]",
            -990.0 + 20.0 * a,
            -780.0 + 40.0 * b,
            -1960.0 + 156.0 * c
        ));
    }
    text.push_str("]}");
    let points = dir.path().join("p.json");
    std::fs::write(&points, text).unwrap();
    let points = points.to_str().unwrap();

    // pretty JSON to a device: streamed through, not staged in memory
    run(&["analyse", design, "--points", points, "--out", "/dev/null"]);
    #[cfg(target_os = "linux")]
    {
        let peak = children_peak_rss();
        // 1.4 GB (measured) for 200,000 points when the report was built in
        // memory, so about 350 MB for these
        assert!(peak < 120 << 20, "analyse of {n} points peaked at {} MB", peak >> 20);
    }

    let out = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let (csv, jsonl, compact) = (out("a.csv"), out("a.jsonl"), out("a.json"));
    run(&["analyse", design, "--points", points, "--format", "csv", "--out", &csv]);
    run(&[
        "analyse", design, "--points", points, "--format", "jsonl", "--out", &jsonl,
    ]);
    run(&[
        "analyse", design, "--points", points, "--format", "compact", "--out", &compact,
    ]);
    let csv_text = std::fs::read_to_string(&csv).unwrap();
    let jsonl_text = std::fs::read_to_string(&jsonl).unwrap();
    assert_eq!(csv_text.lines().count(), n + 1);
    assert_eq!(jsonl_text.lines().count(), n + 1);
    let compact_text = std::fs::read_to_string(&compact).unwrap();
    assert_eq!(compact_text.lines().count(), 1);
    let report: serde_json::Value = serde_json::from_str(&compact_text).unwrap();
    let poses = report["poses"].as_array().unwrap();
    assert_eq!(poses.len(), n);
    // JSON Lines: the header and then exactly the report's poses
    let mut lines = jsonl_text.lines();
    let head: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    assert_eq!(head["pose_count"], n);
    assert_eq!(head["units"], report["units"]);
    for (line, pose) in lines.zip(poses).step_by(997) {
        assert_eq!(&serde_json::from_str::<serde_json::Value>(line).unwrap(), pose);
    }
    // CSV: units in the header, the report's numbers in the rows, nulls empty
    let mut rows = csv_text.lines();
    let cols: Vec<&str> = rows.next().unwrap().split(',').collect();
    for c in [
        "x_mm",
        "sigma_p",
        "sigma_r_rad_per_mm",
        "tau_1_N",
        "tension_margin_N",
        "singularity",
    ] {
        assert!(cols.contains(&c), "{c} not in {cols:?}");
    }
    let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    for (row, pose) in rows.zip(poses).step_by(101) {
        let f: Vec<&str> = row.split(',').collect();
        let num = |name: &str| f[col(name)].parse::<f64>().ok();
        assert_eq!(num("y_mm"), pose["position"][1].as_f64());
        assert_eq!(num("sigma_r_rad_per_mm"), pose["sigma_r"].as_f64());
        assert_eq!(num("tau_3_N"), pose["tensions"][2].as_f64());
        assert_eq!(num("tension_margin_N"), pose["tension_margin"].as_f64());
        assert_eq!(f[col("in_sew")], pose["in_sew"].to_string());
        assert_eq!(f[col("singularity")], pose["singularity"].as_str().unwrap_or(""));
    }
    let outside = poses.iter().filter(|p| p["in_sew"] == false).count();
    assert!(outside > 0 && outside < n, "{outside} of {n} outside the SEW");

    // --threads: the same bytes on 1 and 3 threads
    let (one, three) = (out("t1.csv"), out("t3.csv"));
    run(&[
        "analyse",
        design,
        "--points",
        points,
        "--format",
        "csv",
        "--threads",
        "1",
        "--out",
        &one,
    ]);
    run(&[
        "--threads",
        "3",
        "analyse",
        design,
        "--points",
        points,
        "--format",
        "csv",
        "--out",
        &three,
    ]);
    let one = std::fs::read(&one).unwrap();
    assert!(one == csv_text.as_bytes() && one == std::fs::read(&three).unwrap());
}
