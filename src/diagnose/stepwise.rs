//! Stepwise diagnosis: forward selection of effects. At each step every remaining
//! candidate is refitted on top of the effects already taken (from their optimum);
//! (after step one, screened by brief fits and the best few fitted fully),
//! the best is taken while it lowers BIC by more than [`BIC_THRESHOLD`] and the
//! error is still above the floor — the noise itself, not the looser band of the
//! single-step verdict, so a second real effect is not lost because the first one
//! came close. The path records how the earlier effects' values moved (one that
//! collapses when another enters was a stand-in), and a backward check at the end
//! drops every effect that is no longer needed.
//!
//! Every model on the path is the chain [`add_in_turn`] builds from its effects in
//! order, each fitted from the optimum of the model before — what `fit --add a,b,c`
//! runs — so any step is reproduced by adding its `effects`.

use super::eligibility::{self, Ineligible};
use super::floor::Floor;
use super::resemblance::{Resemblance, resemblance};
use super::{BIC_THRESHOLD, Candidate, NOISE_LEVEL_FACTOR, Window, fit_candidates, worst_windows};
use crate::effects::{Effect, EffectClass, is_flexible};
use crate::fit::{
    ByChannel, Estimate, FitError, FitReport, Method, Problem, Target, bic, fit,
    levenberg_marquardt, report_name,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;

/// At most this many effects unless `--max-effects` says otherwise.
pub const DEFAULT_MAX_EFFECTS: usize = 3;
/// An earlier effect "collapsed" when a new one came in if its first parameter lost
/// more than this fraction of its distance from the off value.
pub const COLLAPSE_FRACTION: f64 = 0.5;

/// Why the path ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The RMS error reached the floor.
    Floor,
    /// No remaining candidate lowers BIC by more than the threshold.
    NotSignificant,
    /// The path holds the most effects allowed.
    MaxEffects,
    /// Candidates would lower BIC by more than the threshold, but none of them is
    /// eligible (a value at a bound or outside its plausible range).
    NoEligible,
}

impl StopReason {
    /// The name in the JSON document: `floor`, `not_significant`, `max_effects`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Floor => "floor",
            Self::NotSignificant => "not_significant",
            Self::MaxEffects => "max_effects",
            Self::NoEligible => "no_eligible",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Floor => "the error reached the floor",
            Self::NotSignificant => "no further candidate lowers BIC by more than the threshold",
            Self::MaxEffects => "the largest number of effects allowed was reached",
            Self::NoEligible => {
                "the candidates that would lower BIC enough need values at a bound or outside their plausible range"
            }
        })
    }
}

/// How an earlier effect's parameter moved when a new effect came in.
#[derive(Debug, Clone, Serialize)]
pub struct Moved {
    pub effect: String,
    pub param: String,
    pub before: f64,
    pub after: f64,
    pub unit: &'static str,
    /// The effect's size fell by more than [`COLLAPSE_FRACTION`] towards its off
    /// value: it stood in for the new one.
    pub collapsed: bool,
}

/// One step of the path: an effect added, or one swapped for another.
#[derive(Debug, Clone, Serialize)]
pub struct Step {
    pub effect: String,
    /// What the effect stands for.
    pub class: EffectClass,
    /// A flexible torque (free timing or shape), offered only once the eligible
    /// physical effects were exhausted.
    pub flexible: bool,
    /// For an active torque: what its torque over the swing resembles.
    pub resembles: Option<Resemblance>,
    /// Candidates of this step that ranked above the one taken but could not be
    /// chosen, and what they would have needed.
    #[serde(serialize_with = "crate::cycle::as_messages")]
    pub passed_over: Vec<Ineligible>,
    /// The effect this one replaced (a swap of the replacement pass), if any.
    pub replaces: Option<String>,
    /// The model's effects after this step, in the order `fit --add` takes them to
    /// reproduce it.
    pub effects: Vec<String>,
    pub rms_deg_before: f64,
    pub rms_deg_after: f64,
    pub rms_deg_by_channel_before: ByChannel,
    pub rms_deg_by_channel_after: ByChannel,
    /// BIC with the effect minus BIC without it (the model of the step before).
    pub delta_bic: f64,
    /// Every effect on the path after this step: its fitted parameters ± standard errors.
    pub params: BTreeMap<String, BTreeMap<String, Estimate>>,
    /// The earlier effects' parameters, before and after this step.
    pub moved: Vec<Moved>,
    /// The next best candidate of this step, and its ΔBIC.
    pub runner_up: Option<(String, f64)>,
    /// Where the residual left after this step is largest.
    pub worst_windows: Vec<Window>,
    /// The model after this step and its fit (for reports).
    #[serde(skip)]
    pub problem: Problem,
    #[serde(skip)]
    pub fit: FitReport,
}

/// Whether an effect of the model is still needed: the model built again without it.
#[derive(Debug, Clone, Serialize)]
pub struct BackwardCheck {
    pub effect: String,
    /// BIC without the effect minus BIC with it (positive: the effect is worth it).
    pub delta_bic_without: f64,
    pub rms_deg_without: f64,
    pub needed: bool,
    /// The effect was not needed and was left out of the final model (the cheapest
    /// to leave out first, then the checks again).
    pub dropped: bool,
}

/// The stepwise result, flattened into the diagnosis document.
#[derive(Debug, Clone, Serialize)]
pub struct Stepwise {
    pub path: Vec<Step>,
    /// The effects of the final model, in the order they came in (`fit --add` them).
    pub final_effects: Vec<String>,
    pub stopped_because: StopReason,
    pub max_effects: usize,
    pub final_rms_deg: f64,
    pub final_rms_deg_by_channel: ByChannel,
    /// The final error is within [`NOISE_LEVEL_FACTOR`] of the floor.
    pub explained: bool,
    pub backward: Vec<BackwardCheck>,
    /// The best candidate the path could not take at its end, and why.
    #[serde(serialize_with = "eligibility::as_message")]
    pub best_ineligible: Option<Ineligible>,
    pub conclusion: String,
    /// The final model and its fit (for reports).
    #[serde(skip)]
    pub final_problem: Problem,
    #[serde(skip)]
    pub final_fit: FitReport,
}

/// A model on the path: its effects in order and, for each prefix, the model and
/// its fit (`fits[i]` has the first `i + 1` effects).
#[derive(Clone)]
struct Chain {
    effects: Vec<Arc<dyn Effect>>,
    fits: Vec<(Problem, FitReport)>,
}

impl Chain {
    fn names(&self) -> Vec<String> {
        self.effects.iter().map(|e| e.name().to_string()).collect()
    }

    /// The model with the first `k` effects (`k = 0`: the baseline).
    fn prefix<'a>(&'a self, k: usize, base: &'a (Problem, FitReport)) -> &'a (Problem, FitReport) {
        if k == 0 { base } else { &self.fits[k - 1] }
    }

    fn last<'a>(&'a self, base: &'a (Problem, FitReport)) -> &'a (Problem, FitReport) {
        self.prefix(self.effects.len(), base)
    }

    /// This chain's first `k` effects followed by `rest`, the fits of the prefix kept.
    fn rebuilt(
        &self,
        k: usize,
        rest: Vec<Arc<dyn Effect>>,
        base: &(Problem, FitReport),
    ) -> Result<Self, FitError> {
        let from = self.prefix(k, base);
        let more = add_in_turn(&from.0, &from.1, &rest, Method::LevenbergMarquardt)?;
        let mut effects = self.effects[..k].to_vec();
        effects.extend(rest);
        let mut fits = self.fits[..k].to_vec();
        fits.extend(more);
        Ok(Self { effects, fits })
    }

    /// This chain without its effect `j`.
    fn without(&self, j: usize, base: &(Problem, FitReport)) -> Result<Self, FitError> {
        self.rebuilt(j, self.effects[j + 1..].to_vec(), base)
    }
}

/// `effects` added to `base` (fitted: `base_fit`) in turn, each fitted from the
/// optimum of the model before, as the stepwise path takes them: the model and its
/// fit after each. What `walkcycle fit --add a,b,c` runs, so with the path's
/// Levenberg–Marquardt it reproduces any step.
pub fn add_in_turn(
    base: &Problem,
    base_fit: &FitReport,
    effects: &[Arc<dyn Effect>],
    method: Method,
) -> Result<Vec<(Problem, FitReport)>, FitError> {
    let mut out: Vec<(Problem, FitReport)> = Vec::with_capacity(effects.len());
    for e in effects {
        let (p, r) = out.last().map_or((base, base_fit), |(p, r)| (p, r));
        let q = super::with_effect(p, &r.fitted, e.clone());
        let fitted = fit(&q, method)?;
        out.push((q, fitted));
    }
    Ok(out)
}

/// Every effect's fitted parameters (free ones only), by effect and parameter name.
fn effect_params(p: &Problem, r: &FitReport) -> BTreeMap<String, BTreeMap<String, Estimate>> {
    let mut out: BTreeMap<String, BTreeMap<String, Estimate>> = BTreeMap::new();
    for (i, f) in p.free.iter().enumerate() {
        if let Target::Effect(e, k) = f.target {
            let effect = &p.effects[e].effect;
            out.entry(effect.name().to_string()).or_default().insert(
                effect.params()[k].name.clone(),
                r.params[&report_name(p, i)].clone(),
            );
        }
    }
    out
}

fn moved(
    p: &Problem,
    before: &BTreeMap<String, BTreeMap<String, Estimate>>,
    after: &BTreeMap<String, BTreeMap<String, Estimate>>,
) -> Vec<Moved> {
    let mut out = Vec::new();
    for (effect, params) in before {
        let Some(spec) = p.effects.iter().find(|a| a.effect.name() == effect) else {
            continue;
        };
        for (k, (name, b)) in params.iter().enumerate() {
            let Some(a) = after.get(effect).and_then(|m| m.get(name)) else {
                continue;
            };
            let off = spec
                .effect
                .params()
                .iter()
                .find(|q| &q.name == name)
                .map_or(0.0, |q| q.off);
            let first = k == 0;
            out.push(Moved {
                effect: effect.clone(),
                param: name.clone(),
                before: b.value,
                after: a.value,
                unit: b.unit,
                collapsed: first
                    && (a.value - off).abs() < (1.0 - COLLAPSE_FRACTION) * (b.value - off).abs(),
            });
        }
    }
    out
}

/// The problem at the point `x` of its free parameters (so a refit starts there)
/// without its effect `drop`.
pub(super) fn without_effect(p: &Problem, x: &[f64], drop: usize) -> Problem {
    let mut q = super::with_effect(p, x, p.effects[drop].effect.clone());
    q.effects.truncate(p.effects.len());
    q.free.truncate(p.free.len());
    q.effects.remove(drop);
    q.free
        .retain(|f| !matches!(f.target, Target::Effect(e, _) if e == drop));
    for f in &mut q.free {
        if let Target::Effect(e, k) = f.target
            && e > drop
        {
            f.target = Target::Effect(e - 1, k);
        }
    }
    q
}

/// Each effect of `chain` left out in turn (the chain built again without it) and
/// the cost in BIC; the rebuilt chains beside the checks.
fn backward_checks(
    chain: &Chain,
    base: &(Problem, FitReport),
) -> Vec<(BackwardCheck, Option<Chain>)> {
    use rayon::prelude::*;
    let r = &chain.last(base).1;
    (0..chain.effects.len())
        .into_par_iter()
        .map(|j| {
            let without = chain.without(j, base).ok();
            let (delta, rms) = without
                .as_ref()
                .map_or((f64::INFINITY, f64::INFINITY), |w| {
                    let f = &w.last(base).1;
                    (f.bic - r.bic, f.rms_deg)
                });
            let check = BackwardCheck {
                effect: chain.effects[j].name().to_string(),
                delta_bic_without: delta,
                rms_deg_without: rms,
                needed: delta > BIC_THRESHOLD,
                dropped: false,
            };
            (check, without)
        })
        .collect()
}

/// The backward check: while some effect costs no more than the threshold to leave
/// out, the cheapest is dropped and the others checked again. Returns the final
/// chain and every check (the dropped ones first, in the order they went).
fn backward(mut chain: Chain, base: &(Problem, FitReport)) -> (Chain, Vec<BackwardCheck>) {
    let mut dropped = Vec::new();
    loop {
        let checks = backward_checks(&chain, base);
        let cheapest = checks
            .iter()
            .enumerate()
            // A model left without an effect must still be possible.
            .filter(|(_, (c, w))| {
                !c.needed && w.as_ref().is_some_and(|w| chain_reason(w, base).is_none())
            })
            .min_by(|a, b| a.1.0.delta_bic_without.total_cmp(&b.1.0.delta_bic_without))
            .map(|(j, _)| j);
        let Some(j) = cheapest else {
            dropped.extend(checks.into_iter().map(|c| c.0));
            return (chain, dropped);
        };
        let (mut check, without) = checks.into_iter().nth(j).expect("a check per effect");
        check.dropped = true;
        dropped.push(check);
        chain = without.expect("a dropped effect's chain was built");
    }
}

/// Candidates kept by [`screen`] for full refits (more in turn while none of those
/// fitted is eligible).
pub const SCREEN_KEEP: usize = 4;
/// Levenberg–Marquardt iterations of a screening fit.
const SCREEN_ITERATIONS: usize = 6;

/// Why the model at the end of `chain` cannot be chosen, looking at every effect the
/// path added (a value of an earlier effect may be pushed to a bound by a later one).
fn chain_reason(chain: &Chain, base: &(Problem, FitReport)) -> Option<Ineligible> {
    let (p, r) = chain.last(base);
    eligibility::check(p, r, base.0.effects.len())
}

/// The candidates of a round with each one's eligibility judged on the whole model
/// it makes (every effect the path added), best first.
fn judged(
    mut round: Vec<(Candidate, (Problem, FitReport))>,
    first_effect: usize,
) -> Vec<(Candidate, (Problem, FitReport))> {
    for (c, (p, r)) in &mut round {
        c.reason = eligibility::check(p, r, first_effect);
        c.eligible = c.reason.is_none();
    }
    round
}

/// The remaining candidates of a later step: each added to `p` and fitted briefly
/// (LM from the warm start, few iterations, no restarts: its cost can only be higher
/// than a full fit's), and the [`SCREEN_KEEP`] best of them fitted fully, best first;
/// while none of those lowering BIC by more than the threshold is eligible, the next
/// [`SCREEN_KEEP`] as well.
fn screen(
    p: &Problem,
    r: &FitReport,
    remaining: &[Arc<dyn Effect>],
    first_effect: usize,
    progress: &(dyn Fn() + Sync),
) -> Vec<(Candidate, (Problem, FitReport))> {
    use rayon::prelude::*;
    let mut quick: Vec<(f64, Arc<dyn Effect>)> = remaining
        .par_iter()
        .map(|e| {
            // Charged against the diagnosis's deadline like every fit of the path.
            let q = super::with_effect(p, &r.fitted, e.clone()).metered();
            let lm = levenberg_marquardt(&q, &q.start(), SCREEN_ITERATIONS);
            let rss = q
                .residuals(&lm.x)
                .map_or(f64::INFINITY, |v| v.iter().map(|x| x * x).sum());
            progress();
            (bic(rss, 3 * q.samples(), lm.x.len()), e.clone())
        })
        .collect();
    quick.sort_by(|a, b| a.0.total_cmp(&b.0));
    let order: Vec<Arc<dyn Effect>> = quick.into_iter().map(|q| q.1).collect();
    let mut round = Vec::new();
    for chunk in order.chunks(SCREEN_KEEP) {
        round.extend(judged(fit_candidates(p, r, chunk, &|| {}).0, first_effect));
        let found = round
            .iter()
            .any(|c| c.0.eligible && c.1.1.bic - r.bic < -BIC_THRESHOLD);
        // Quick fits below the threshold are not worth a full one.
        if found || round.iter().all(|c| c.1.1.bic - r.bic >= -BIC_THRESHOLD) {
            break;
        }
    }
    round.sort_by(|a, b| a.0.delta_bic.total_cmp(&b.0.delta_bic));
    round
}

/// The candidates of `round` that could be taken: eligible and significant against
/// `r`, best first; and the ineligible ones that ranked above the best of them.
fn takeable(
    round: &[(Candidate, (Problem, FitReport))],
    r: &FitReport,
) -> (Vec<(Candidate, (Problem, FitReport))>, Vec<Ineligible>) {
    let significant = |c: &(Candidate, (Problem, FitReport))| c.1.1.bic - r.bic < -BIC_THRESHOLD;
    let ok: Vec<_> = round
        .iter()
        .filter(|c| c.0.eligible && significant(c))
        .cloned()
        .collect();
    let passed: Vec<Ineligible> = round
        .iter()
        .take_while(|c| ok.first().is_none_or(|b| b.0.effect != c.0.effect))
        .filter(|c| significant(c))
        .filter_map(|c| c.0.reason.clone())
        .collect();
    (ok, passed)
}

/// A step from the model `from` to the end of `to`, whose last effect is the best
/// of `round` (the runner-up is its second).
fn step(
    from: &(Problem, FitReport),
    to: &Chain,
    base: &(Problem, FitReport),
    round: &[(Candidate, (Problem, FitReport))],
    passed_over: Vec<Ineligible>,
    replaces: Option<String>,
    duration: f64,
) -> Step {
    let (p, r) = from;
    let (bp, br) = to.last(base);
    let before = effect_params(p, r);
    let after = effect_params(bp, br);
    let taken = to.effects.last().expect("a step adds an effect");
    let resembles = (taken.class() == EffectClass::Active)
        .then(|| resemblance(bp, br, bp.effects.len() - 1))
        .flatten();
    Step {
        effect: round[0].0.effect.clone(),
        class: taken.class(),
        flexible: is_flexible(taken.as_ref()),
        resembles,
        passed_over,
        replaces,
        effects: to.names(),
        rms_deg_before: r.rms_deg,
        rms_deg_after: br.rms_deg,
        rms_deg_by_channel_before: r.rms_deg_by_channel,
        rms_deg_by_channel_after: br.rms_deg_by_channel,
        delta_bic: br.bic - r.bic,
        moved: moved(bp, &before, &after),
        params: after,
        runner_up: round
            .get(1)
            .map(|c| (c.0.effect.clone(), c.1.1.bic - r.bic)),
        worst_windows: worst_windows(br, None, duration),
        problem: bp.clone(),
        fit: br.clone(),
    }
}

/// Most passes of forward steps and swaps (each pass adds or swaps at least once).
const MAX_PASSES: usize = 6;

/// Walk the path from the baseline `base` (fitted: `base_fit`). `first_round` is
/// the single-step diagnosis's candidate table (best first), reused as step one.
///
/// Physical before flexible: the steps choose among the eligible passive,
/// measurement and one-parameter torque candidates; only when none of them lowers
/// BIC by more than the threshold (and the floor is not reached) are the flexible
/// torques (pulses, profiles: free timing or shape) offered too, so a flexible
/// torque never stands in for physical effects the data can name. A candidate whose
/// model has a value at a bound or outside its plausible range is never taken.
///
/// Forward steps until a stop; then a replacement pass: each effect taken is left
/// out in turn, the others refitted, and every candidate not in the model tried in
/// its place; a swap is made if the model built with it lowers BIC by more than the
/// threshold against the current model (a flexible effect that stood in for a real
/// one in an early step gives way to it), and the forward steps resume. At the end
/// the backward check drops what is no longer needed.
pub fn walk(
    base: &Problem,
    base_fit: &FitReport,
    first_round: &[(Candidate, (Problem, FitReport))],
    candidates: &[Arc<dyn Effect>],
    floor: &Floor,
    max_effects: usize,
    progress: &(dyn Fn() + Sync),
) -> Stepwise {
    let duration = base_fit.residuals.last().map_or(0.0, |r| r[0]);
    let first_effect = base.effects.len();
    let base = &(base.clone(), base_fit.clone());
    let mut chain = Chain {
        effects: Vec::new(),
        fits: Vec::new(),
    };
    let mut path: Vec<Step> = Vec::new();
    // Whether the flexible torques are offered yet.
    let mut flexible_open = false;
    let any_flexible = candidates.iter().any(|e| is_flexible(e.as_ref()));
    let by_name = |name: &str| candidates.iter().find(|e| e.name() == name).cloned();
    let not_in = |chain: &Chain, also: Option<&str>, open: bool| -> Vec<Arc<dyn Effect>> {
        candidates
            .iter()
            .filter(|e| {
                chain.effects.iter().all(|t| t.name() != e.name())
                    && Some(e.name()) != also
                    && (open || !is_flexible(e.as_ref()))
            })
            .cloned()
            .collect()
    };
    let mut stopped_because = StopReason::NotSignificant;
    let mut best_ineligible: Option<Ineligible> = None;
    for _ in 0..MAX_PASSES {
        stopped_because = loop {
            let (p, r) = chain.last(base);
            if chain.effects.len() >= max_effects {
                break StopReason::MaxEffects;
            }
            if r.rms_deg <= floor.deg {
                break StopReason::Floor;
            }
            let round: Vec<_> = if path.is_empty() {
                first_round
                    .iter()
                    .filter(|c| flexible_open || !c.0.flexible)
                    .cloned()
                    .collect()
            } else {
                screen(
                    p,
                    r,
                    &not_in(&chain, None, flexible_open),
                    first_effect,
                    progress,
                )
            };
            let (ok, passed) = takeable(&round, r);
            let Some(best) = ok
                .first()
                .and_then(|b| by_name(&b.0.effect).map(|e| (e, b.1.clone())))
            else {
                if !flexible_open && any_flexible {
                    flexible_open = true;
                    continue;
                }
                best_ineligible = passed.into_iter().next();
                break if best_ineligible.is_some() {
                    StopReason::NoEligible
                } else {
                    StopReason::NotSignificant
                };
            };
            best_ineligible = None;
            // The full fit of the best candidate is the chain's next link.
            let mut next = chain.clone();
            next.effects.push(best.0);
            next.fits.push(best.1);
            path.push(step(
                chain.last(base),
                &next,
                base,
                &ok,
                passed,
                None,
                duration,
            ));
            chain = next;
        };
        // The replacement pass.
        let (p, r) = chain.last(base);
        let first = p.effects.len() - chain.effects.len();
        let swap = (0..chain.effects.len()).find_map(|j| {
            let old = chain.effects[j].name();
            let q = without_effect(p, &r.fitted, first + j);
            let rq = fit(&q, Method::LevenbergMarquardt).ok()?;
            let round = screen(
                &q,
                &rq,
                &not_in(&chain, Some(old), flexible_open),
                first_effect,
                progress,
            );
            let (ok, passed) = takeable(&round, r);
            let best = ok.first().and_then(|b| by_name(&b.0.effect))?;
            // The model as `fit --add` builds it must be better too, and possible.
            let mut rest = chain.effects[j + 1..].to_vec();
            rest.push(best);
            let swapped = chain.rebuilt(j, rest, base).ok()?;
            let better = swapped.last(base).1.bic - r.bic < -BIC_THRESHOLD
                && chain_reason(&swapped, base).is_none();
            better.then(|| (old.to_string(), ok, passed, swapped))
        });
        let Some((old, round, passed, swapped)) = swap else {
            break;
        };
        path.push(step(
            chain.last(base),
            &swapped,
            base,
            &round,
            passed,
            Some(old),
            duration,
        ));
        chain = swapped;
    }
    let (chain, backward) = if chain.effects.is_empty() {
        (chain, Vec::new())
    } else {
        backward(chain, base)
    };
    let (p, r) = chain.last(base).clone();
    let taken = chain.names();
    let explained = r.rms_deg <= NOISE_LEVEL_FACTOR * floor.deg;
    let mut conclusion = conclusion(
        &taken,
        &r,
        duration,
        floor,
        explained,
        stopped_because,
        &backward,
    );
    if let Some(b) = &best_ineligible {
        conclusion += &format!("; the best remaining candidate cannot be taken: {b}");
    }
    Stepwise {
        path,
        final_effects: taken,
        stopped_because,
        max_effects,
        final_rms_deg: r.rms_deg,
        final_rms_deg_by_channel: r.rms_deg_by_channel,
        explained,
        backward,
        best_ineligible,
        conclusion,
        final_problem: p,
        final_fit: r,
    }
}

fn conclusion(
    taken: &[String],
    r: &FitReport,
    duration: f64,
    floor: &Floor,
    explained: bool,
    stop: StopReason,
    backward: &[BackwardCheck],
) -> String {
    let effects = if taken.is_empty() {
        "the baseline".to_string()
    } else {
        taken.join(" + ")
    };
    let dropped: Vec<&str> = backward
        .iter()
        .filter(|b| b.dropped)
        .map(|b| b.effect.as_str())
        .collect();
    let mut m = if explained {
        format!(
            "explained to the uncertainty by {effects}: RMS {:.2} deg against {:.2} deg ({})",
            r.rms_deg, floor.deg, floor.source
        )
    } else {
        let shape = worst_windows(r, None, duration)
            .first()
            .map_or(String::new(), |w| {
                format!(
                    ", largest in {} {:.3}-{:.3} s ({}), {:.2} deg",
                    w.channel, w.t_start_s, w.t_end_s, w.phase, w.rms_deg
                )
            });
        format!(
            "a structured residual remains after {effects}: RMS {:.2} deg, {:.1}× the uncertainty of {:.2} deg ({}){shape}",
            r.rms_deg,
            r.rms_deg / floor.deg.max(1e-9),
            floor.deg,
            floor.source
        )
    };
    m += &format!("; stopped because {stop}");
    if !dropped.is_empty() {
        m += &format!(
            "; the backward check dropped {}, no longer needed once the others were in",
            dropped.join(", ")
        );
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::effects::{ActiveEffect, builtin};
    use crate::fit::synthetic::Synthesis;

    /// Synthetic data with `hidden` effects (name, size), and its baseline fitted.
    fn baseline(seed: u64, hidden: &[(&str, f64)]) -> (Problem, FitReport) {
        let mut s = Synthesis::trial_like();
        s.seed = seed;
        s.effects = hidden
            .iter()
            .map(|(n, v)| ActiveEffect::with_value(builtin(n).unwrap(), *v).unwrap())
            .collect();
        let p = s.baseline_problem().unwrap();
        let r = fit(&p, Method::LevenbergMarquardt).unwrap();
        (p, r)
    }

    fn chain_of(base: &(Problem, FitReport), names: &[&str]) -> Chain {
        let effects: Vec<Arc<dyn Effect>> = names.iter().map(|n| builtin(n).unwrap()).collect();
        let fits = add_in_turn(&base.0, &base.1, &effects, Method::LevenbergMarquardt).unwrap();
        Chain { effects, fits }
    }

    #[test]
    fn the_backward_check_drops_a_stand_in_and_an_effect_that_does_nothing() {
        let base = baseline(3, &[("knee_viscosity", 0.5), ("thigh_point_mass", 2.0)]);
        // The flexible pulse first, as greedy forward selection takes it; once the two
        // real effects are in, it explains nothing more.
        let full = chain_of(&base, &["knee_pulse", "thigh_point_mass", "knee_viscosity"]);
        let full_fit = full.last(&base).1.clone();
        let (kept, checks) = backward(full, &base);
        assert_eq!(
            kept.names(),
            ["thigh_point_mass", "knee_viscosity"],
            "{checks:?}"
        );
        let pulse = &checks[0];
        assert!(
            pulse.dropped && !pulse.needed && pulse.effect == "knee_pulse",
            "{checks:?}"
        );
        assert!(pulse.delta_bic_without <= BIC_THRESHOLD, "{pulse:?}");
        // The dropped model's fit is the one the check measured, and the two real
        // effects left are both needed.
        let kept_fit = &kept.last(&base).1;
        assert!((kept_fit.bic - full_fit.bic - pulse.delta_bic_without).abs() < 1e-9);
        assert!(kept_fit.rms_deg <= 1.25 * 0.4, "{}", kept_fit.rms_deg);
        assert_eq!(checks.len(), 3);
        assert!(
            checks[1..].iter().all(|c| c.needed && !c.dropped),
            "{checks:?}"
        );

        // An effect the data do not need (a θ marker offset on data without one) is
        // dropped, the hidden one kept.
        let base = baseline(5, &[("knee_viscosity", 0.6)]);
        let (kept, checks) = backward(chain_of(&base, &["knee_viscosity", "offset_theta"]), &base);
        assert_eq!(kept.names(), ["knee_viscosity"], "{checks:?}");
        assert!(
            checks
                .iter()
                .any(|c| c.effect == "offset_theta" && c.dropped)
        );
    }
}
