//! Issue 8: walks from gait parameters, sweeps, shards and the optimum walk.

use walkcycle::cycle::SimOptions;
use walkcycle::fit::shoot::{ShootSetup, end_configuration};
use walkcycle::gait::optimize::{Bounds, optimize};
use walkcycle::gait::sweep::{self, Axis, Grid};
use walkcycle::gait::*;
use walkcycle::model::Params;
use walkcycle::model::walker::Layout;
use walkcycle::shard::Shard;

fn gait(v: f64, s: f64, f: f64, a_deg: f64) -> GaitParams {
    GaitParams {
        speed_m_s: v,
        step_length_m: s,
        swing_fraction: f,
        toe_off_angle_rad: a_deg.to_radians(),
    }
}

fn small_grid() -> Grid {
    Grid {
        speed_m_s: Axis::fixed(1.2),
        step_length_m: Axis {
            start: 0.5,
            stop: 0.6,
            count: 3,
        },
        // Periodic walks need a short double support (docs/gait.md).
        swing_fraction: Axis {
            start: 0.86,
            stop: 0.92,
            count: 4,
        },
        toe_off_angle_rad: Axis::fixed(20f64.to_radians()),
    }
}

#[test]
fn toe_on_the_ground_at_toe_off_and_heel_at_heel_strike() {
    let settings = WalkSettings::default();
    for g in [gait(1.2, 0.6, 0.9, 20.0), gait(1.0, 0.5, 0.9, 25.0)] {
        let o = construct_walk(&g, &settings);
        let w = o
            .walk
            .as_ref()
            .unwrap_or_else(|| panic!("{:?}", o.infeasible));
        let mut p = Params::default();
        p.toe_off_angle_rad = g.toe_off_angle_rad;
        let d = p.derived().foot;
        let a = g.toe_off_angle_rad;
        // The trailing toe: d ahead of the ankle along the foot, at angle A.
        let ankle = swing_ankle(&p, &w.q0_rad);
        let toe = [ankle[0] + d * a.cos(), ankle[1] - d * a.sin()];
        assert!(toe[1].abs() <= 1e-9, "toe height {}", toe[1]);
        assert!(
            (toe[0] + (g.step_length_m - d)).abs() <= 1e-9,
            "toe x {}",
            toe[0]
        );
        assert!(w.q0_rad[1] > w.q0_rad[2], "knee flexed at toe-off");
        // The shot swing ends with the heel on the floor, S ahead, knee straight.
        let setup = ShootSetup {
            params: p,
            layout: Layout::default(),
            options: SimOptions::default(),
            q0_rad: w.q0_rad,
            target_rad: w.q_heel_strike_rad,
            swing_time_s: g.swing_time_s(),
            guess_rad_s: None,
            max_iterations: 0,
            tolerance_rad: 0.0,
        };
        let (q_end, lock) = end_configuration(&setup, &w.qdot0_rad_s).unwrap();
        assert!(lock.is_some());
        let heel = swing_ankle(&p, &q_end);
        assert!(heel[1].abs() <= 1e-9, "heel height {}", heel[1]);
        assert!(
            (heel[0] - g.step_length_m).abs() <= 1e-9,
            "heel x {}",
            heel[0]
        );
        assert!((w.heel_strike_t_s - w.swing_time_s).abs() < 1e-6);
        assert!(w.knee_lock_t_s < w.heel_strike_t_s && w.heel_strike_t_s < w.toe_off_t_s);
        assert!(w.stability_index.is_finite() && w.stability_index > 0.0);
        assert!(w.cost_of_transport > 0.0);
    }
}

#[test]
fn books_balance_and_infeasible_points_carry_a_reason() {
    let t = sweep::run_sweep(&small_grid(), Shard::ALL, &WalkSettings::default(), &|| {});
    assert_eq!(t.rows.len(), 12);
    let mut feasible = 0;
    for r in &t.rows {
        match (&r.outcome.walk, &r.outcome.infeasible) {
            (Some(w), None) => {
                feasible += 1;
                assert!(
                    w.books_residual_j.abs() <= 1e-6,
                    "row {}: residual {}",
                    r.index,
                    w.books_residual_j
                );
                let j = serde_json::to_value(w).unwrap();
                for (k, v) in j.as_object().unwrap() {
                    assert!(!v.is_null(), "row {}: {k} is not a number", r.index);
                }
            }
            (None, Some(reason)) => assert!(!reason.message().is_empty()),
            other => panic!("row {}: {other:?}", r.index),
        }
    }
    assert!(feasible >= 3, "{feasible} feasible walks");
    // Known infeasible points: out of range, and a scuffing swing.
    let s = WalkSettings::default();
    let o = construct_walk(&gait(1.0, 2.0, 0.5, 20.0), &s);
    assert_eq!(
        o.infeasible.as_ref().map(|r| r.code()),
        Some("invalid_input")
    );
    let o = construct_walk(&gait(1.2, 0.6, 0.5, 20.0), &s);
    let r = o.infeasible.expect("a long double support cannot repeat");
    assert_eq!(r.code(), "no_double_support", "{}", r.message());
    assert!(o.walk.is_none());
}

#[test]
fn sharded_and_merged_equals_unsharded() {
    let grid = small_grid();
    let s = WalkSettings::default();
    let whole = sweep::run_sweep(&grid, Shard::ALL, &s, &|| {});
    let shards: Vec<_> = (0..3)
        .map(|i| {
            let t = sweep::run_sweep(&grid, Shard { index: i, count: 3 }, &s, &|| {});
            assert!(t.rows.iter().all(|r| r.index % 3 == i));
            // Through the files' text, as `walkcycle merge` reads them.
            sweep::from_json(&sweep::to_json(&t)).unwrap()
        })
        .collect();
    let merged = sweep::merge(&[shards[2].clone(), shards[0].clone(), shards[1].clone()]).unwrap();
    assert_eq!(sweep::to_json(&merged), sweep::to_json(&whole));
    assert_eq!(sweep::to_csv(&merged), sweep::to_csv(&whole));
    assert!(
        sweep::merge(&shards[..2]).is_err(),
        "a missing shard is an error"
    );
}

#[test]
fn optimum_no_worse_than_its_start_grid() {
    // Periodic walks exist only with a short double support: swing fractions near 0.9.
    let bounds = Bounds {
        lower: [0.4, 0.84, 15f64.to_radians()],
        upper: [0.7, 0.93, 25f64.to_radians()],
    };
    let r = optimize(1.2, &bounds, 3, 40, &WalkSettings::default()).unwrap();
    assert!(r.cost_of_transport.is_finite());
    for (g, c) in &r.grid_costs {
        assert!(
            r.cost_of_transport <= *c,
            "grid point {g:?} has cost {c} < {}",
            r.cost_of_transport
        );
    }
    assert!(r.optimum.feasible());
}
