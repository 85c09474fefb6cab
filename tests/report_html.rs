//! The HTML report is whole: every link and image resolves, every page defines the
//! angles, names its data file without a machine's directories, explains ΔBIC and
//! "explained", and the fit page names the effects it added.

mod common;
use common::cli;
use std::path::Path;

/// Every `href="..."` and `src="..."` of a page.
fn references(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for key in ["href=\"", "src=\""] {
        let mut rest = html;
        while let Some(i) = rest.find(key) {
            rest = &rest[i + key.len()..];
            let end = rest.find('"').unwrap();
            out.push(rest[..end].to_string());
        }
    }
    out
}

/// Every reference is relative and names a file next to the page; SVGs are whole.
fn assert_references_resolve(page: &Path, refs: &[String]) {
    for r in refs {
        assert!(!r.starts_with('/') && !r.contains("://"), "{page:?}: {r}");
        let target = page.parent().unwrap().join(r);
        assert!(target.is_file(), "{page:?}: broken reference {r}");
        if r.ends_with(".svg") {
            let svg = std::fs::read_to_string(&target).unwrap();
            assert!(
                svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
                "{r}"
            );
        }
    }
}

#[test]
fn the_demo_report_has_no_broken_link_and_reads_at_a_glance() {
    let dir = std::env::temp_dir().join(format!("walkcycle-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, out, err) = cli(&["demo", "--report", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // The Plug-in Gait sample's five complete swings, each against the file's moments.
    let compared = out
        .lines()
        .filter(|l| l.trim_start().starts_with("swing ") && l.contains("knee r "))
        .count();
    assert_eq!(compared, 5, "{out}");
    // The subject's walker: hip to floor from the sample's joint centres (thigh 0.416
    // m, shank 0.374-0.380 m, ankle centre 0.067-0.072 m up, measured apart).
    let l_m: f64 = out
        .split("on the subject's walker (L = ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no subject's walker in:\n{out}"));
    assert!((l_m - (0.416 + 0.377 + 0.0695)).abs() < 0.005, "L = {l_m}");
    for page in ["diagnosis", "fit"] {
        let path = dir.join(page).join("index.html");
        let html = std::fs::read_to_string(&path).unwrap();
        assert!(html.starts_with("<!doctype html>") && html.ends_with("</html>"));
        let refs = references(&html);
        assert!(refs.iter().any(|r| r == "angles.svg"), "{page}: {refs:?}");
        assert!(
            refs.iter().any(|r| r.contains("index.html")),
            "{page} links the other page"
        );
        assert_references_resolve(&path, &refs);
        let tmp = dir.to_str().unwrap();
        assert!(
            !html.contains(tmp),
            "{page}: the report's own location is baked in"
        );
        assert!(
            html.contains("hidden_effect.csv"),
            "{page}: the data file by name"
        );
        assert!(html.contains("ΔBIC: the change of the Bayesian information criterion"));
        assert!(html.contains("Knee flexion is σ − φ, hip flexion σ − θ"));
        let fit_svg = std::fs::read_to_string(dir.join(page).join("fit.svg")).unwrap();
        assert!(fit_svg.contains("knee flexion σ − φ") && fit_svg.contains("hip flexion σ − θ"));
    }
    let diagnosis = std::fs::read_to_string(dir.join("diagnosis/index.html")).unwrap();
    assert!(diagnosis.contains("explained: the fraction of the baseline"));
    let fit = std::fs::read_to_string(dir.join("fit/index.html")).unwrap();
    assert!(fit.contains("effects added: knee_viscosity"), "{fit}");
    assert!(fit.contains("knee_viscosity.b3_extra"));
    // The real trial's swing follows the loop to its end: the stepwise path is drawn.
    let trial_page = dir.join("trial/index.html");
    let trial = std::fs::read_to_string(&trial_page).unwrap();
    let refs = references(&trial);
    for svg in [
        "error_falls.svg",
        "residuals_steps.svg",
        "stick_figures.svg",
    ] {
        assert!(refs.iter().any(|r| r == svg), "trial: {svg} in {refs:?}");
    }
    assert_references_resolve(&trial_page, &refs);
    assert!(
        trial.contains("subject01_walk_IK"),
        "trial: the data file by name"
    );
    // The inverse dynamics of the Plug-in Gait sample: one torque plot per swing.
    let inverse_page = dir.join("inverse/index.html");
    let inverse = std::fs::read_to_string(&inverse_page).unwrap();
    let refs = references(&inverse);
    assert_eq!(
        refs.iter().filter(|r| r.starts_with("torque")).count(),
        5,
        "{refs:?}"
    );
    assert_references_resolve(&inverse_page, &refs);
}

/// `walkcycle simulate --gait walk --steps 4 FLAG PATH`, which must succeed.
fn simulate_four_steps(flag: &str, path: &Path) {
    let args = ["simulate", "--gait", "walk", "--steps", "4"];
    let (code, _, err) = cli(&[&args[..], &[flag, path.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{err}");
}

#[test]
fn simulate_out_follows_each_physical_leg_across_heel_strikes() {
    let dir = std::env::temp_dir().join(format!("walkcycle-legs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("walk.csv");
    simulate_four_steps("--out", &out);
    let text = std::fs::read_to_string(Path::new(&out)).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let (stance, theta, sigma, phi) = (
        col("stance_leg"),
        col("theta_rad"),
        col("sigma_rad"),
        col("phi_rad"),
    );
    let legs = [
        [col("left_thigh_rad"), col("left_shank_rad")],
        [col("right_thigh_rad"), col("right_shank_rad")],
    ];
    let mut swaps = 0;
    for w in rows.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let s = a[stance] as usize;
        assert_eq!(a[legs[s][0]], a[theta]);
        assert_eq!(a[legs[s][1]], a[theta]);
        assert_eq!(a[legs[1 - s][0]], a[sigma]);
        assert_eq!(a[legs[1 - s][1]], a[phi]);
        if a[stance] != b[stance] {
            swaps += 1;
            // θ, σ, φ jump at the heel strike; each leg's thigh moves on smoothly.
            assert!((a[theta] - b[theta]).abs() > 0.2, "θ swaps legs");
            for leg in legs {
                assert!(
                    (a[leg[0]] - b[leg[0]]).abs() < 0.02,
                    "a thigh is continuous"
                );
            }
        }
    }
    assert!(swaps >= 3, "{swaps} heel strikes swapped the legs");
}

#[test]
fn simulate_report_plots_each_leg_over_a_multi_step_walk() {
    let dir = std::env::temp_dir().join(format!("walkcycle-walk-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    simulate_four_steps("--report", &dir);
    let page = dir.join("index.html");
    let html = std::fs::read_to_string(&page).unwrap();
    let refs = references(&html);
    assert!(refs.iter().any(|r| r == "legs.svg") && refs.iter().any(|r| r == "angles.svg"));
    assert_references_resolve(&page, &refs);
    assert!(html.contains("4 heel strike(s)"), "{html}");
    assert!(html.contains("left leg") && html.contains("right leg"));
    let svg = std::fs::read_to_string(dir.join("legs.svg")).unwrap();
    for caption in [
        "thigh from the downward vertical",
        "knee flexion thigh − shank",
    ] {
        assert!(svg.contains(caption), "{caption}");
    }
    // Two legs in three panels, and one vertical line per event in each panel.
    assert!(svg.matches("<polyline").count() >= 6);
}
