//! Legs that differ: one model with two physical legs, each keeping its own segments
//! and knee through the leg swap, so a prosthetic leg swings every other step.

use walkcycle::config::ModelConfig;
use walkcycle::cycle::{EndReason, EventKind, Gait, SimOptions, Simulation, Symmetry};
use walkcycle::model::legs::{KneeSpec, KneeStage, SegmentSpec};
use walkcycle::model::walker::Leg;
use walkcycle::model::{Model, Params};

fn walk(model: Model, heel_strikes: usize) -> Simulation {
    let opts = SimOptions {
        stop_after_heel_strikes: Some(heel_strikes),
        ..SimOptions::default()
    };
    let mut sim = Simulation::from_model(model, Gait::periodic_walk(), opts).unwrap();
    sim.run_until(60.0).unwrap();
    sim
}

/// The right shank as its own body, `mass_scale` times the Dempster shank's mass.
fn right_shank(mass_scale: f64) -> Model {
    let p = Params::default();
    let d = p.derived();
    let mut model = Model::new(p);
    model.bodies.per_leg.right.shank = Some(SegmentSpec {
        mass_kg: d.m3 * mass_scale,
        com_frac: p.shank_com_frac,
        inertia_kgm2: 0.0,
        length_m: None,
    });
    model
}

#[test]
fn a_leg_given_as_the_shared_leg_walks_exactly_as_the_default_model() {
    let base = walk(Model::new(Params::default()), 11);
    let same = walk(right_shank(1.0), 11);
    assert_eq!(same.end_reason(), Some(&EndReason::Completed));
    assert_eq!(base.events().len(), same.events().len());
    for (a, b) in base.events().iter().zip(same.events()) {
        assert_eq!(a.kind, b.kind);
        assert!(
            (a.t_s - b.t_s).abs() < 1e-9,
            "{:?}: {} vs {}",
            a.kind,
            a.t_s,
            b.t_s
        );
    }
    let sym = Symmetry::of(same.steps());
    assert!(sym.step_time_asymmetry.abs() < 1e-8 && sym.step_length_asymmetry.abs() < 1e-8);
}

#[test]
fn each_walker_carries_the_swinging_legs_own_shank_and_the_whole_bodys_mass() {
    let model = right_shank(0.5);
    let d = model.params.derived();
    let shank_mass = |w: &walkcycle::model::Walker| -> f64 {
        w.chain
            .bodies
            .iter()
            .filter(|b| b.name.starts_with("swing") && b.point.coeff[2] != 0.0)
            .map(|b| b.mass_kg)
            .sum()
    };
    let left_stands = model.walker(Leg::Left);
    let right_stands = model.walker(Leg::Right);
    assert!((shank_mass(&left_stands) - 0.5 * d.m3).abs() < 1e-12);
    assert!((shank_mass(&right_stands) - d.m3).abs() < 1e-12);
    // The lighter leg makes the whole walker lighter by the same amount, whichever
    // leg stands.
    for w in [&left_stands, &right_stands] {
        let total = w.chain.total_mass();
        assert!((total - (d.m_total - 0.5 * d.m3)).abs() < 1e-9, "{total}");
        assert!((w.derived.m_total - total).abs() < 1e-9);
    }
}

#[test]
fn a_ten_step_walk_with_a_lighter_right_shank_balances_each_legs_books_and_limps() {
    let run = |scale: f64| {
        let sim = walk(right_shank(scale), 11);
        assert_eq!(
            sim.end_reason(),
            Some(&EndReason::Completed),
            "scale {scale}"
        );
        assert!(sim.steps().len() >= 10);
        for s in sim.steps() {
            let rel = s.books_residual_j().abs() / s.energy_start_j.abs();
            assert!(rel <= 1e-8, "step {}: books off by {rel:e}", s.index);
        }
        // The right leg swings in the steps the left leg stands on, every other one.
        let kl: Vec<_> = sim
            .events()
            .iter()
            .filter(|e| e.kind == EventKind::KneeLock)
            .map(|e| e.stance_leg)
            .collect();
        for (i, leg) in kl.iter().enumerate() {
            assert_eq!(*leg, if i % 2 == 0 { Leg::Left } else { Leg::Right });
        }
        let sym = Symmetry::of(sim.steps());
        assert_eq!(sym.left.steps + sym.right.steps, sim.steps().len());
        for b in [&sym.left, &sym.right] {
            assert!(b.books_residual_j.abs() < 1e-6);
            assert!(b.knee_lock_loss_j > 0.0 && b.heel_strike_loss_j > 0.0);
        }
        println!(
            "right shank x{scale}: step time asymmetry {:+.4}, step length asymmetry {:+.4}",
            sym.step_time_asymmetry, sym.step_length_asymmetry
        );
        sym
    };
    let (a, b) = (run(0.99), run(0.98));
    // A lighter right shank: the right leg's steps take longer and are shorter, and
    // the limp grows in proportion to the difference while it is small.
    assert!(a.step_time_asymmetry > 0.01 && a.step_length_asymmetry < -0.01);
    let ratio = b.step_time_asymmetry / a.step_time_asymmetry;
    assert!((1.7..2.4).contains(&ratio), "asymmetry ratio {ratio}");
}

#[test]
fn a_prosthetic_knees_damping_and_spring_are_in_the_books() {
    let mut model = right_shank(0.98);
    model.bodies.per_leg.right.knee = KneeSpec {
        early: KneeStage {
            flexion_damping_nms: 0.3,
            extension_damping_nms: 0.6,
            spring_nm_per_rad: 2.0,
            spring_rest_deg: 10.0,
        },
        ..KneeSpec::default()
    };
    let sim = walk(model, 5);
    let steps = sim.steps_with_partial();
    assert!(steps.len() >= 2);
    let mut spring_work = 0.0;
    for s in &steps {
        let rel = s.books_residual_j().abs() / s.energy_start_j.abs();
        assert!(rel <= 1e-8, "step {}: books off by {rel:e}", s.index);
        spring_work += s.input_work_j.abs();
    }
    assert!(spring_work > 1e-3, "the spring did work: {spring_work}");
    let plain = walk(right_shank(0.98), 5);
    // The device dissipates: more viscous loss on the right leg's swing (step 0).
    assert!(steps[0].viscous_loss_j > plain.steps()[0].viscous_loss_j + 1e-3);
}

#[test]
fn a_longer_right_leg_raises_the_hip_when_it_stands() {
    let mut model = Model::new(Params::default());
    let d = model.params.derived();
    model.bodies.per_leg.right.shank = Some(SegmentSpec {
        mass_kg: d.m3,
        com_frac: 0.437,
        inertia_kgm2: 0.0,
        length_m: Some(d.l2 + 0.02),
    });
    let l = model.walker(Leg::Left);
    let r = model.walker(Leg::Right);
    assert!((l.hip.coeff[0] + d.l).abs() < 1e-12);
    assert!((r.hip.coeff[0] + d.l + 0.02).abs() < 1e-12);
    assert!((l.ankle.coeff[2] - (d.l2 + 0.02)).abs() < 1e-12);
    assert!((r.ankle.coeff[2] - d.l2).abs() < 1e-12);
}

#[test]
fn model_files_give_each_leg_its_own_parts_and_refuse_bad_values() {
    let cfg = ModelConfig::default()
        .apply_toml(
            "[legs.right]\nprosthesis = \"hale-1990-transfemoral\"\nshank = { mass_kg = 2.0 }\n\
             [legs.right.knee]\nextension_damping_nms = 1.5\n",
            "m.toml",
        )
        .unwrap();
    let right = &cfg.bodies.per_leg.right;
    assert!(cfg.bodies.per_leg.left.is_default());
    let shank = right.shank.unwrap();
    assert_eq!(shank.mass_kg, 2.0);
    assert_eq!(shank.com_frac, 0.40, "the preset's centre stays");
    assert_eq!(right.knee.early.extension_damping_nms, 1.5);
    assert_eq!(right.knee.early.flexion_damping_nms, 0.5);
    assert_eq!(right.prosthesis.as_deref(), Some("hale-1990-transfemoral"));
    let bad = |text: &str| {
        ModelConfig::default()
            .apply_toml(text, "m.toml")
            .unwrap_err()
            .to_string()
    };
    let e = bad("[legs.right.knee]\nflexion_damping_nms = -1.0\n");
    assert!(
        e.contains("m.toml") && e.contains("[legs.right]") && e.contains("flexion_damping_nms")
    );
    assert!(e.contains("allowed [0, 1000]"), "{e}");
    let e = bad("[legs.middle]\nshank = { mass_kg = 1.0, com_frac = 0.4 }\n");
    assert!(
        e.contains("unknown leg 'middle'") && e.contains("left, right"),
        "{e}"
    );
    let e = bad("[legs.left]\nshank = { mass_kg = 1.0 }\n");
    assert!(e.contains("shank needs mass_kg and com_frac"), "{e}");
    let e = bad("[legs.left]\nprosthesis = \"peg\"\n");
    assert!(
        e.contains("unknown prosthesis 'peg'") && e.contains("osl-walking"),
        "{e}"
    );
}
