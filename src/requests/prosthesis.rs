//! A prosthesis design as a request: the subject's sound side (a model), a prosthesis
//! preset, the design parameters free between bounds; answered with the document
//! `walkcycle prosthesis --json` prints (schema walkcycle.prosthesis/1): the sound
//! swing's targets, the design map, the best design with each target's error, the
//! sensitivities there, the hip work, and a walk with the prosthetic leg.

use super::RequestError;
use crate::config::ModelConfig;
use crate::cycle::{SimOptions, Simulation, Symmetry};
use crate::prosthesis::design::{
    DesignPoint, DesignProblem, Free, Sensitivity, SwingMetrics, TargetErrors, Tolerances, best_of,
};
use crate::prosthesis::presets::preset_leg;
use serde::Serialize;

/// A design of the right leg's prosthesis against the sound (left) leg.
#[derive(Debug, Clone)]
pub struct ProsthesisRequest {
    /// The subject: the sound leg's model (its right leg is replaced).
    pub model: ModelConfig,
    /// The prosthesis preset's name (`data/prostheses/NAME.toml`).
    pub prosthesis: String,
    /// The free design parameters, `NAME` or `NAME=LO:HI`.
    pub free: Vec<String>,
    /// Grid points per free parameter of the design map.
    pub grid_per_param: usize,
    /// Heel strikes of the walk with the best design.
    pub walk_heel_strikes: usize,
    pub tolerances: Tolerances,
}

impl ProsthesisRequest {
    pub fn new(model: ModelConfig, prosthesis: &str) -> Self {
        Self {
            model,
            prosthesis: prosthesis.to_string(),
            free: vec![
                "knee.flexion_damping_nms".into(),
                "knee.extension_damping_nms".into(),
            ],
            grid_per_param: 20,
            walk_heel_strikes: 11,
            tolerances: Tolerances::default(),
        }
    }
}

/// The most designs a map may have: enough for a fine map of three parameters.
pub const MAX_DESIGNS: usize = 100_000;

/// A free parameter as the document names it.
#[derive(Debug, Clone, Serialize)]
pub struct FreeDoc {
    pub name: &'static str,
    pub unit: &'static str,
    pub lower: f64,
    pub upper: f64,
    pub description: &'static str,
}

/// The best design and how close it came.
#[derive(Debug, Clone, Serialize)]
pub struct BestDesign {
    /// Free parameter name → value.
    pub values: std::collections::BTreeMap<&'static str, f64>,
    pub swing: SwingMetrics,
    pub errors: TargetErrors,
    /// The fraction each error is of its tolerance's.
    pub swing_time_error: f64,
    pub peak_knee_flexion_error_deg: f64,
    /// Hip work of the prosthetic swing over the sound swing's.
    pub hip_work_ratio: f64,
    /// Designs the local search ran after the map.
    pub local_evaluations: usize,
}

/// A walk with the best design on the right leg.
#[derive(Debug, Clone, Serialize)]
pub struct WalkDoc {
    pub complete_steps: usize,
    pub end: String,
    pub symmetry: Symmetry,
}

/// The document (schema walkcycle.prosthesis/1).
#[derive(Debug, Clone, Serialize)]
pub struct ProsthesisDoc {
    pub schema: &'static str,
    pub prosthesis: String,
    pub prosthetic_leg: &'static str,
    pub free: Vec<FreeDoc>,
    pub tolerances: Tolerances,
    /// The sound swing: the targets.
    pub sound: SwingMetrics,
    /// The prosthesis as the preset gives it, unchanged.
    pub preset: DesignPoint,
    pub grid_per_param: usize,
    /// Every design of the map (values in the order of `free`).
    pub map: Vec<DesignPoint>,
    pub best: BestDesign,
    pub sensitivities: Vec<Sensitivity>,
    /// Whether the best design meets the swing time and peak knee flexion tolerances.
    pub reached: bool,
    /// What the result means, in words.
    pub verdict: String,
    pub walk: WalkDoc,
}

impl ProsthesisRequest {
    /// The design problem the request poses, checked.
    pub fn problem(&self) -> Result<DesignProblem, RequestError> {
        let prosthesis =
            preset_leg(&self.prosthesis).map_err(|m| RequestError::option("prosthesis", m))?;
        if self.free.is_empty() {
            return Err(RequestError::option(
                "free",
                "name at least one design parameter, e.g. knee.flexion_damping_nms",
            ));
        }
        let mut free = Vec::new();
        for spec in &self.free {
            let f = Free::parse(spec).map_err(|m| RequestError::option("free", m))?;
            if free.iter().any(|g: &Free| g.param.name == f.param.name) {
                return Err(RequestError::option(
                    "free",
                    format!("{} is named twice", f.param.name),
                ));
            }
            free.push(f);
        }
        let designs = (self.grid_per_param as f64).powi(free.len() as i32);
        if self.grid_per_param < 2 || designs > MAX_DESIGNS as f64 {
            return Err(RequestError::option(
                "grid",
                format!(
                    "{} points per parameter over {} parameters: allowed 2 or more, at most {MAX_DESIGNS} designs",
                    self.grid_per_param,
                    free.len()
                ),
            ));
        }
        Ok(DesignProblem {
            sound: self.model.model(),
            prosthesis,
            gait: self.model.gait,
            options: SimOptions {
                stop_after_heel_strikes: None,
                ..self.model.options
            },
            free,
            tolerances: self.tolerances,
        })
    }
}

/// Run the design: the map (`tick` after each design), the local optimum, the
/// sensitivities and the walk.
pub fn run_prosthesis(
    req: &ProsthesisRequest,
    tick: &(dyn Fn() + Sync),
) -> Result<ProsthesisDoc, RequestError> {
    let problem = req.problem()?;
    let sound = problem
        .sound_swing()
        .map_err(|e| RequestError::option("prosthesis", e))?;
    let preset_values: Vec<f64> = problem
        .free
        .iter()
        .map(|f| f.param.get(&problem.prosthesis).unwrap_or(f.lower))
        .collect();
    let preset = problem.evaluate(&preset_values, &sound);
    let map = problem.map(req.grid_per_param, &sound, tick);
    let start = best_of(&map)
        .ok_or_else(|| {
            RequestError::option(
                "free",
                crate::prosthesis::design::DesignError::NoFeasibleDesign,
            )
        })?
        .clone();
    let step = 0.5 / (req.grid_per_param - 1) as f64;
    let (best, evals) = problem.optimise(&start, step, &sound, 400);
    let errors = best.errors.expect("the search keeps a feasible design");
    let swing = best.metrics.expect("feasible");
    let sensitivities = problem.sensitivities(&best, &sound);
    let reached = errors.reached(&req.tolerances);
    let values = problem
        .free
        .iter()
        .zip(&best.values)
        .map(|(f, v)| (f.param.name, *v))
        .collect();
    let verdict = if reached {
        format!(
            "the design reproduces the sound swing: swing time within {:.2} % and peak knee flexion within {:.2} deg",
            100.0 * errors.swing_time_error.abs(),
            errors.peak_knee_flexion_error_deg.abs()
        )
    } else {
        format!(
            "the design space cannot reach the targets: the closest design has swing time error {:+.2} % \
             (tolerance {:.1} %) and peak knee flexion error {:+.2} deg (tolerance {:.1} deg); widen the bounds \
             or free another parameter",
            100.0 * errors.swing_time_error,
            100.0 * req.tolerances.swing_time_frac,
            errors.peak_knee_flexion_error_deg,
            req.tolerances.peak_knee_flexion_deg
        )
    };
    let walk = walk_with(&problem, &best.values, req.walk_heel_strikes);
    Ok(ProsthesisDoc {
        schema: "walkcycle.prosthesis/1",
        prosthesis: req.prosthesis.clone(),
        prosthetic_leg: "right",
        free: problem
            .free
            .iter()
            .map(|f| FreeDoc {
                name: f.param.name,
                unit: f.param.unit,
                lower: f.lower,
                upper: f.upper,
                description: f.param.description,
            })
            .collect(),
        tolerances: req.tolerances,
        sound,
        preset,
        grid_per_param: req.grid_per_param,
        map,
        best: BestDesign {
            values,
            swing,
            swing_time_error: errors.swing_time_error,
            peak_knee_flexion_error_deg: errors.peak_knee_flexion_error_deg,
            errors,
            hip_work_ratio: swing.hip_work_j / sound.hip_work_j,
            local_evaluations: evals,
        },
        sensitivities,
        reached,
        verdict,
        walk,
    })
}

/// A walk of `heel_strikes` with the design on the right leg: its books per leg and
/// its symmetry (a walk that ends early reports the steps it completed).
fn walk_with(problem: &DesignProblem, values: &[f64], heel_strikes: usize) -> WalkDoc {
    let opts = SimOptions {
        stop_after_heel_strikes: Some(heel_strikes),
        ..problem.options
    };
    let run =
        Simulation::from_model(problem.model_at(values), problem.gait, opts).and_then(|mut sim| {
            sim.run_until(60.0)?;
            Ok(sim)
        });
    match run {
        Ok(sim) => WalkDoc {
            complete_steps: sim.steps().len(),
            end: sim
                .end_reason()
                .map_or("not ended".into(), |e| e.to_string()),
            symmetry: Symmetry::of(sim.steps()),
        },
        Err(e) => WalkDoc {
            complete_steps: 0,
            end: e.to_string(),
            symmetry: Symmetry::default(),
        },
    }
}
