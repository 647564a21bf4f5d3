//! Adversarial inputs to the exploration and export commands (issue
//! "Reliability of the exploration and export commands"): each case ran as
//! written once ended in an abort, a panic, injected code or a wrong number;
//! now each gives a clear error or a correct result.

mod common;
use common::{manifest, run, text};

/// Sweep counts far past the cap are refused from the counts alone,
/// before any value is made: no 8 TB allocation (exit 134), no "capacity
/// overflow" panic (exit 101), for one axis and for a product that
/// overflows usize.
#[test]
fn huge_sweeps_are_refused_before_anything_is_allocated() {
    let spec = manifest("designs/prototype-mm-opt.json");
    for params in [
        vec!["frame_radius=800:3000:1000000000000"],
        vec!["frame_radius=800:3000:18446744073709551615"],
        vec!["frame_radius=800:3000:300000000"],
        vec!["frame_radius=800:3000:9223372036854775808", "segment_angle=-80:80:4"],
        vec!["frame_radius=800:3000:101", "segment_angle=-80:80:100"],
    ] {
        let mut args = vec!["sweep".to_string(), spec.display().to_string()];
        for p in &params {
            args.push(format!("--param={p}"));
        }
        let o = run(&args);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{params:?}: {e}");
        assert!(
            e.contains("--param") && e.contains("expected at most 10000 in all"),
            "{params:?}: {e}"
        );
        assert!(!e.contains("panicked") && e.lines().count() <= 2, "{params:?}: {e}");
    }
}
