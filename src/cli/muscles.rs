//! `walkcycle muscles`: a trial's EMG envelopes against the active joint torques its
//! swings need.

use super::args::ModelArgs;
use super::swings::TrialArgs;
use crate::requests::inverse::cutoff;
use crate::requests::muscles::{MusclesOutcome, MusclesRequest, run_muscles};
use crate::requests::muscles_json::max_delay_s;
use clap::Args;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    walkcycle muscles --data data/c3d/Vicon_analysis.c3d\n  \
    walkcycle muscles --data data/c3d/Vicon_analysis.c3d --json --report muscles/\n  \
    walkcycle muscles --data trial.c3d --emg left.hip_flexors=EMG11,right.hip_flexors=EMG12,left.hamstrings=EMG3\n  \
    walkcycle muscles --data walk_IK.mot --grf walk_grf.mot --emg-table walk_emg.sto\n\n\
    Each EMG channel is band-passed (zero-lag 2nd-order Butterworth, 20-450 Hz), full-wave \
    rectified, low-passed (6 Hz) into an envelope and normalised to its peak over the record. \
    Channels are taken for muscles from their labels and descriptions (hip flexors, iliopsoas, \
    rectus femoris, hamstrings, semitendinosus, biceps femoris, quadriceps, vastus, \
    gastrocnemius, tibialis anterior, gluteus maximus; sides from the file's EMG:SIDE, \
    left/right or an L/R/G/D prefix); unnamed pairs are taken as left then right (say so \
    otherwise with --emg). For each complete swing, the active torque of each joint action \
    (the inverse-dynamics remainder: net torque less what the passive model supplies, signed \
    positive in the action's direction) is correlated with the envelope of the muscle group \
    that produces it (hip flexors: hip flexion; hamstrings: knee flexion and hip extension; \
    quadriceps: knee extension; rectus femoris: hip flexion and knee extension) at the best \
    electromechanical delay in 0-150 ms. See docs/muscles.md.")]
pub struct MusclesArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// A whole trial (.c3d with EMG in its ANALOG group; or .mot/.sto/.trc with --emg-table).
    #[arg(long, value_name = "TRIAL")]
    pub data: PathBuf,
    #[command(flatten)]
    pub trial: TrialArgs,
    /// Which channel records which muscle: LEG.MUSCLE=CHANNEL,... (LEG left or right;
    /// MUSCLE hip_flexors, rectus_femoris, hamstrings, quadriceps, gastrocnemius,
    /// tibialis_anterior, gluteus_maximus). With a mapping no other channel is used.
    #[arg(long, value_name = "MAP")]
    pub emg: Option<String>,
    /// EMG from a table instead of the trial: CSV (`time,NAME [UNIT],...`) or OpenSim
    /// Storage (.sto/.mot), time in s on the trial's clock.
    #[arg(long = "emg-table", value_name = "FILE")]
    pub emg_table: Option<PathBuf>,
    /// Band-pass edges (Hz), LOW-HIGH.
    #[arg(
        long = "emg-band-hz",
        default_value = "20-450",
        value_name = "LOW-HIGH"
    )]
    pub band_hz: String,
    /// Envelope low-pass cutoff (Hz).
    #[arg(long = "envelope-hz", default_value_t = 6.0, value_name = "F")]
    pub envelope_hz: f64,
    /// Onset/offset threshold: a fraction of the swing's envelope (and torque) range
    /// above its minimum; the burst is the run above it around the peak.
    #[arg(long = "onset-fraction", default_value_t = 0.25, value_name = "X")]
    pub onset_fraction: f64,
    /// Largest electromechanical delay searched (ms).
    #[arg(long = "max-delay-ms", default_value_t = 150.0, value_name = "MS")]
    pub max_delay_ms: f64,
    /// Cutoff of the kinematics' low-pass for the inverse dynamics (Hz; 0: unfiltered).
    #[arg(long = "cutoff-hz", default_value_t = crate::inverse::DEFAULT_CUTOFF_HZ, value_name = "F")]
    pub cutoff_hz: f64,
    /// Print exactly the JSON document (schema walkcycle.muscles/1).
    #[arg(long)]
    pub json: bool,
    /// Write per swing and action a plot of torque and envelope, and an index.html, into DIR.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

/// The request the flags describe.
pub fn request(a: &MusclesArgs) -> Result<MusclesRequest, String> {
    let mut req = MusclesRequest::new(a.model.resolve()?, a.data.clone());
    req.cutoff_hz = cutoff(a.cutoff_hz).map_err(|e| format!("--cutoff-hz {e}"))?;
    req.legs = a.trial.legs()?;
    req.trial = a.trial.options()?;
    req.emg_map = a.emg.clone();
    req.emg_table = a.emg_table.clone();
    let band = a
        .band_hz
        .split_once('-')
        .and_then(|(l, h)| Some([l.trim().parse().ok()?, h.trim().parse().ok()?]))
        .ok_or_else(|| {
            format!(
                "--emg-band-hz '{}': expected LOW-HIGH in Hz, e.g. 20-450",
                a.band_hz
            )
        })?;
    req.settings.band_hz = band;
    req.settings.envelope_hz = a.envelope_hz;
    req.settings.onset_fraction = a.onset_fraction;
    req.search.onset_fraction = a.onset_fraction;
    req.search.max_delay_s =
        max_delay_s(a.max_delay_ms).map_err(|e| format!("--max-delay-ms {e}"))?;
    Ok(req)
}

pub fn run(a: &MusclesArgs) -> Result<(), String> {
    let req = request(a)?;
    let (doc, out) = run_muscles(&req).map_err(|e| e.flag_text())?;
    if let Some(dir) = &a.report {
        super::muscles_report::write(dir, &out)?;
    }
    if a.json {
        super::print_json(&doc)
    } else {
        print!("{}", summary(&out));
        Ok(())
    }
}

/// The channels, each swing's comparisons and the across-swing table as text.
pub fn summary(out: &MusclesOutcome) -> String {
    let mut o = String::new();
    for (a, e) in &out.envelopes {
        let _ = writeln!(
            o,
            "channel {}: {} ({}; envelope peak {:.3e} {})",
            a.channel, a.why, e.rate_hz, e.peak, e.unit
        );
    }
    for p in &out.problems {
        let _ = writeln!(o, "not used: {}", p.message);
    }
    for s in &out.swings {
        let _ = writeln!(
            o,
            "swing {} ({:?}): {:.3}-{:.3} s",
            s.number, s.torques.leg, s.torques.toe_off_s, s.torques.heel_strike_s
        );
        for c in &s.comparisons {
            let r = &c.result;
            let _ = writeln!(
                o,
                "  {} {:<9} {:<15} {:<6} r {:.2} at {:3.0} ms (r0 {:.2}); torque peak {:3.0} %, envelope on {:3.0} % peak {:3.0} % off {:3.0} %",
                c.joint,
                c.direction,
                c.muscle.key(),
                c.channel,
                r.r,
                r.delay_s * 1000.0,
                r.r_at_zero_delay,
                r.torque.peak_pct,
                r.envelope.onset_pct,
                r.envelope.peak_pct,
                r.envelope.offset_pct
            );
        }
        for p in &s.problems {
            let _ = writeln!(o, "  not compared: {}", p.message);
        }
    }
    let _ = writeln!(o, "across swings (mean ± sd):");
    for x in &out.across {
        let _ = writeln!(
            o,
            "  {} {:<9} {:<15} n {:2}: r {:.2} ± {:.2} (median {:.2}, min {:.2}), delay {:.0} ± {:.0} ms, envelope onset {:.0} ± {:.0} %, peak {:.0} ± {:.0} %",
            x.joint,
            x.direction,
            x.muscle.key(),
            x.comparisons,
            x.r.mean,
            x.r.sd,
            x.r_median,
            x.r_min,
            x.delay_s.mean * 1000.0,
            x.delay_s.sd * 1000.0,
            x.envelope_onset_pct.mean,
            x.envelope_onset_pct.sd,
            x.envelope_peak_pct.mean,
            x.envelope_peak_pct.sd
        );
    }
    o
}

/// The demo's step 7: the sample's EMG against its swings' active torques, on the
/// walker scaled to the subject's joint centres.
pub fn demo_step(path: &std::path::Path, report_dir: &std::path::Path) -> Result<(), String> {
    use crate::config::ModelConfig;
    println!(
        "\n7. Muscles: the same sample's EMG (EMG1-12, named by its descriptions and EMG:SIDE) against the active torques of its swings:"
    );
    let cut = crate::data::read_swings(path, &Default::default()).map_err(|e| e.to_string())?;
    let subject = cut
        .trial
        .subject
        .and_then(|s| s.walker)
        .ok_or("the sample's joint centres give the subject's walker")?;
    let mut model = ModelConfig::default();
    for (name, v) in [
        ("L", subject.leg_length_m),
        ("L1_frac", subject.thigh_length_frac),
    ] {
        model.set_param(name, v).map_err(|e| e.to_string())?;
    }
    let req = MusclesRequest::new(model, path.to_path_buf());
    let (_, out) = run_muscles(&req).map_err(|e| e.flag_text())?;
    for x in out
        .across
        .iter()
        .filter(|x| x.joint == "hip" || x.muscle.key() == "hamstrings")
    {
        println!(
            "   {} {} against the {} envelope, {} swings: r {:.2} ± {:.2} (median {:.2}, min {:.2}) at a delay of {:.0} ± {:.0} ms; the envelope peaks at {:.0} ± {:.0} % of swing",
            x.joint,
            x.direction,
            x.muscle,
            x.comparisons,
            x.r.mean,
            x.r.sd,
            x.r_median,
            x.r_min,
            1000.0 * x.delay_s.mean,
            1000.0 * x.delay_s.sd,
            x.envelope_peak_pct.mean,
            x.envelope_peak_pct.sd
        );
    }
    println!(
        "   (walkcycle muscles --data data/c3d/Vicon_analysis.c3d --param L={:.3} --param L1_frac={:.3} --report muscles/)",
        subject.leg_length_m, subject.thigh_length_frac
    );
    super::muscles_report::write(report_dir, &out)
}
