//! What a knee controller reads from the walker (the FMU's outputs and the C ABI's
//! WcState), and the knee controller run in process: through the library's torque
//! hook and through the C ABI, against a master that holds its torque over each
//! communication step as a co-simulation does.

use std::ffi::{CStr, CString};
use walkcycle::capi::*;
use walkcycle::cycle::{EventKind, Gait, Phase, SimOptions, Simulation, Snapshot};
use walkcycle::fmi2::variables::{
    Causality, ENUMERATIONS, Output, VarType, Variability, by_name, event_kind_value,
};
use walkcycle::knee_control::{KneeControllerParams, KneeControllerTorques, walker_phase};
use walkcycle::model::Params;

fn walker() -> Simulation {
    Simulation::new(Params::default(), Gait::default(), SimOptions::default()).unwrap()
}

fn message() -> String {
    unsafe { CStr::from_ptr(wc_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

fn c_state(m: *const WcModel) -> WcState {
    let mut s = WcState::default();
    assert_eq!(
        unsafe { wc_model_get_state(m, &mut s) },
        WC_OK,
        "{}",
        message()
    );
    s
}

/// The phase entered at each event kind.
fn phase_after(kind: EventKind) -> Phase {
    match kind {
        EventKind::KneeLock => Phase::LockedSwing,
        EventKind::HeelStrike => Phase::DoubleSupport,
        EventKind::ToeOff => Phase::Swing,
    }
}

#[test]
fn the_controller_outputs_follow_the_walk_and_its_events() {
    let mut sim = walker();
    let h = 1e-3;
    let mut prev: Option<Snapshot> = None;
    let mut events_seen = 0;
    for k in 1..=2000 {
        sim.advance_to(k as f64 * h).unwrap();
        let s = sim.snapshot();
        let real = |o: Output| o.real(&s, 0.0);
        assert_eq!(real(Output::KneeAngle), s.q_rad[1] - s.q_rad[2]);
        assert_eq!(real(Output::KneeRate), s.qdot_rad_s[1] - s.qdot_rad_s[2]);
        assert_ne!(Output::SwingLeg.integer(&s), Output::StanceLeg.integer(&s));
        if s.phase == Phase::LockedSwing {
            assert!(real(Output::KneeAngle).abs() < 1e-9, "{s:?}");
            assert!(real(Output::KneeRate).abs() < 1e-6, "{s:?}");
        }
        let last = sim.events().last();
        assert_eq!(s.last_event_kind, last.map(|e| e.kind));
        assert_eq!(
            Output::LastEvent.integer(&s),
            event_kind_value(last.map(|e| e.kind))
        );
        if let (Some(p), Some(e)) = (prev, last)
            && sim.events().len() > p.event_count
        {
            // A new event since the last communication point: its time is inside
            // the step, the phase is the one it enters (unless a later event of the
            // same step followed), and the swing leg changes only at heel strikes.
            events_seen += 1;
            assert!(p.t_s < e.t_s && e.t_s <= s.t_s + 1e-12);
            assert_eq!(real(Output::LastEventTime), e.t_s);
            if sim.events().len() == p.event_count + 1 {
                assert_eq!(s.phase, phase_after(e.kind));
                assert_eq!(
                    s.swing_leg() != p.swing_leg(),
                    e.kind == EventKind::HeelStrike
                );
            }
        }
        prev = Some(s);
    }
    assert!(events_seen >= 6, "two steps: {events_seen} events");
}

#[test]
fn the_new_outputs_are_documented_as_outputs_and_match_the_c_abi_numbers() {
    for (name, ty, variability) in [
        ("knee_angle", VarType::Real, Variability::Continuous),
        ("knee_rate", VarType::Real, Variability::Continuous),
        ("swing_leg", VarType::Integer, Variability::Discrete),
        (
            "last_event",
            VarType::Enumeration("EventKind"),
            Variability::Discrete,
        ),
        ("phase", VarType::Integer, Variability::Discrete),
        ("last_event_time", VarType::Real, Variability::Discrete),
    ] {
        let v = by_name(name).unwrap_or_else(|| panic!("no variable {name}"));
        assert_eq!(
            (v.causality, v.ty, v.variability),
            (Causality::Output, ty, variability),
            "{name}"
        );
    }
    let (_, _, items) = ENUMERATIONS
        .iter()
        .find(|(n, ..)| *n == "EventKind")
        .unwrap();
    let value = |name: &str| items.iter().find(|(n, ..)| *n == name).unwrap().1;
    assert_eq!(value("none"), WC_EVENT_NONE);
    assert_eq!(value("knee_lock"), WC_EVENT_KNEE_LOCK);
    assert_eq!(value("heel_strike"), WC_EVENT_HEEL_STRIKE);
    assert_eq!(value("toe_off"), WC_EVENT_TOE_OFF);
}

#[test]
fn the_c_abi_state_carries_the_same_controller_inputs() {
    let m = wc_model_new();
    let mut sim = walker();
    let s = c_state(m);
    assert_eq!(
        (s.last_event, s.swing_leg),
        (WC_EVENT_NONE, 1 - s.stance_leg)
    );
    for k in 1..=150 {
        assert_eq!(unsafe { wc_model_advance(m, 0.01) }, WC_OK, "{}", message());
        sim.advance_to(k as f64 * 0.01).unwrap();
        let (c, r) = (c_state(m), sim.snapshot());
        assert!((c.knee_angle - r.knee_flexion_rad()).abs() < 1e-9);
        assert!((c.knee_rate - r.knee_flexion_rate_rad_s()).abs() < 1e-7);
        assert_eq!(c.swing_leg, i32::from(r.swing_leg()));
        assert_eq!(c.last_event, event_kind_value(r.last_event_kind));
        assert!((c.last_event_t - r.last_event_t_s).abs() < 1e-9);
    }
    unsafe { wc_model_free(m) };
}

/// (t, q) of the walk with the controller in process, at the communication points.
fn in_process(params: KneeControllerParams, h: f64, t_end: f64) -> Vec<(f64, [f64; 3], Phase)> {
    let mut sim = walker();
    let hook = KneeControllerTorques(params);
    let n = (t_end / h).round() as usize;
    (1..=n)
        .map(|k| {
            sim.advance_to_with(k as f64 * h, Some(&hook)).unwrap();
            let s = sim.snapshot();
            (s.t_s, s.q_rad, s.phase)
        })
        .collect()
}

/// A co-simulation master in Rust: the controller reads the walker at each
/// communication point and its torque is held over the step (FMI 2.0 Co-Simulation).
fn held(params: KneeControllerParams, h: f64, t_end: f64) -> Vec<(f64, [f64; 3], Phase)> {
    let mut sim = walker();
    let n = (t_end / h).round() as usize;
    (1..=n)
        .map(|k| {
            let s = sim.snapshot();
            let (_, tau) = params
                .control(
                    walker_phase(s.phase),
                    s.knee_flexion_rad(),
                    s.knee_flexion_rate_rad_s(),
                )
                .unwrap();
            sim.set_joint_torques([0.0, tau]).unwrap();
            sim.advance_to(k as f64 * h).unwrap();
            let s = sim.snapshot();
            (s.t_s, s.q_rad, s.phase)
        })
        .collect()
}

/// Largest angle difference where both runs are in the same phase (rad).
fn angle_error(a: &[(f64, [f64; 3], Phase)], b: &[(f64, [f64; 3], Phase)]) -> f64 {
    a.iter()
        .zip(b)
        .filter(|(x, y)| x.2 == y.2)
        .flat_map(|(x, y)| (0..3).map(move |i| (x.1[i] - y.1[i]).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn holding_the_torque_over_a_step_converges_to_the_in_process_controller_at_first_order() {
    let p = KneeControllerParams::default();
    let t_end = 2.0;
    let reference = in_process(p, 1e-3, t_end);
    let mut errors = Vec::new();
    for h in [1e-2, 5e-3, 1e-3] {
        let every = (h / 1e-3_f64).round() as usize;
        let sub: Vec<_> = reference
            .iter()
            .skip(every - 1)
            .step_by(every)
            .copied()
            .collect();
        errors.push(angle_error(&held(p, h, t_end), &sub));
    }
    let order = (errors[0] / errors[2]).log10();
    assert!(errors[2] < 5e-3, "{errors:?}");
    assert!((0.7..1.5).contains(&order), "order {order}: {errors:?}");
    // The controller matters far more than the coupling error.
    let passive = in_process(
        KneeControllerParams {
            max_torque_nm: 1e-12,
            ..p
        },
        1e-3,
        t_end,
    );
    assert!(angle_error(&passive, &reference) > 10.0 * errors[2]);
}

#[test]
fn the_c_abi_runs_the_same_controller_as_the_torque_hook() {
    let p = KneeControllerParams::default();
    let reference = in_process(p, 0.01, 1.5);
    let m = wc_model_new();
    let json = CString::new(serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(
        unsafe { wc_model_set_knee_controller(m, json.as_ptr()) },
        WC_OK,
        "{}",
        message()
    );
    for (t, q, _) in &reference {
        assert_eq!(unsafe { wc_model_advance(m, 0.01) }, WC_OK, "{}", message());
        let s = c_state(m);
        assert!((s.t - t).abs() < 1e-12);
        for i in 0..3 {
            assert!((s.q[i] - q[i]).abs() < 1e-9, "t = {t}: {:?} vs {q:?}", s.q);
        }
    }
    // Removing it gives the passive walk back.
    assert_eq!(
        unsafe { wc_model_set_knee_controller(m, std::ptr::null()) },
        WC_OK
    );
    unsafe { wc_model_free(m) };
}

#[test]
fn bad_controller_parameters_are_named_through_the_c_abi() {
    let m = wc_model_new();
    for (json, needle) in [
        (
            r#"{"late_swing": {"stiffness_nm_rad": -2, "damping_nm_s_rad": 0, "equilibrium_rad": 0}}"#,
            "late_swing_stiffness = -2 N.m/rad is outside [0, 1000]",
        ),
        (r#"{"max_torque": 3}"#, "unknown field `max_torque`"),
        ("{", "knee controller parameters"),
    ] {
        let c = CString::new(json).unwrap();
        assert_eq!(
            unsafe { wc_model_set_knee_controller(m, c.as_ptr()) },
            WC_ERR_INVALID_ARGUMENT
        );
        assert!(message().contains(needle), "{json}: {}", message());
    }
    unsafe { wc_model_free(m) };
}

#[test]
fn docs_list_the_controller_variables() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/fmu.md");
    let text = std::fs::read_to_string(path).unwrap();
    let begin = "<!-- knee-variables:begin (generated: WALKCYCLE_BLESS=1 cargo test --test knee_controller) -->\n";
    let end = "<!-- knee-variables:end -->";
    let a = text.find(begin).expect("begin marker") + begin.len();
    let b = a + text[a..].find(end).expect("end marker");
    let table = knee_controller::variables::markdown_table();
    if text[a..b] != table {
        if std::env::var_os("WALKCYCLE_BLESS").is_some_and(|v| v == "1") {
            std::fs::write(path, format!("{}{table}{}", &text[..a], &text[b..])).unwrap();
        } else {
            panic!(
                "docs/fmu.md's controller table is stale: run WALKCYCLE_BLESS=1 cargo test --test knee_controller"
            );
        }
    }
}
