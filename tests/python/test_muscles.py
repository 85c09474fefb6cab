"""EMG through Python: a trial's analog channels as NumPy arrays with their units, and
the muscles request answering with the CLI's document."""

import numpy as np
import pytest

import walkcycle
from conftest import assert_same_document, cli, cli_json

C3D = "data/c3d/Vicon_analysis.c3d"
IK = "data/opensim/subject01/subject01_walk_IK.mot"
GRF = "data/opensim/subject01/subject01_walk_grf.mot"


def test_the_c3d_emg_channels_are_arrays_on_the_trials_clock_taken_as_muscles_takes_them():
    trial = walkcycle.read_trial(C3D)
    doc = walkcycle.muscles(trial).to_dict()
    # The file's 16 EMG channels at 1800 Hz, in volts as its ANALOG:UNITS say.
    assert len(trial.analog) == 16
    for c in trial.analog:
        assert isinstance(c.values, np.ndarray) and c.values.dtype == np.float64
        assert c.rate_hz == 1800.0 and c.unit == "V"
        assert np.all(np.isfinite(c.values)) and np.std(c.values) > 0
        # On the trial's clock: the analog record spans the marker record.
        t = c.time_s
        assert t.shape == c.values.shape
        assert abs(t[0] - trial.time_s[0]) < 1.0 / trial.rate_hz
        assert abs(t[-1] - trial.time_s[-1]) < 2.0 / trial.rate_hz
    # The channels taken for muscles are the muscles document's, with the same reasons.
    used = doc["channels"]["used"]
    assert [(c.label, c.leg, c.muscle, c.why, c.unit) for c in trial.emg] == [
        (u["channel"], u["leg"], u["muscle"], u["why"], u["unit"]) for u in used]
    unused = {u["channel"]: u["why"] for u in doc["channels"]["unused"]}
    assert {c.label: c.why for c in trial.analog if c.muscle is None} == unused


def test_muscles_is_the_clis_document_for_the_trial_and_for_a_mapping():
    expected = cli_json("muscles", "--data", C3D, "--json")
    got = walkcycle.muscles(C3D)
    assert_same_document(got.to_dict(), expected)
    # Every complete swing of both legs, hip flexion against the hip flexors.
    rows = got.comparisons()
    hip = [r for r in rows if r["joint"] == "hip" and r["muscle"] == "hip_flexors"]
    assert {r["leg"] for r in hip} == {"left", "right"}
    assert all(0.0 <= r["delay_s"] <= 0.15 for r in hip)

    mapping = "left.hip_flexors=EMG11,right.hip_flexors=EMG12,left.hamstrings=EMG3"
    flags = ("--emg", mapping, "--leg", "l", "--max-delay-ms", "120", "--emg-band-hz",
             "25-400", "--envelope-hz", "5", "--cutoff-hz", "8")
    expected = cli_json("muscles", "--data", C3D, "--json", *flags)
    trial = walkcycle.read_trial(C3D, emg=mapping, leg="l")
    assert sorted(c.label for c in trial.emg) == ["EMG11", "EMG12", "EMG3"]
    got = walkcycle.muscles(trial, max_delay_ms=120, band_hz=(25, 400), envelope_hz=5,
                            cutoff_hz=8)
    assert_same_document(got.to_dict(), expected)


def test_bad_emg_settings_and_a_trial_without_emg_raise_with_the_clis_message():
    code, _, err = cli("muscles", "--data", C3D, "--emg", "left.hip_flexors=EMG99",
                       check=False)
    assert code == 2
    with pytest.raises(walkcycle.OptionError) as e:
        walkcycle.read_trial(C3D, emg="left.hip_flexors=EMG99")
    assert str(e.value) in err and "EMG11" in str(e.value)
    with pytest.raises(walkcycle.OptionError, match="max_delay_ms 600: allowed 0 to 500 ms"):
        walkcycle.muscles(C3D, max_delay_ms=600)
    code, _, err = cli("muscles", "--data", C3D, "--max-delay-ms", "600", check=False)
    assert code == 2 and "--max-delay-ms 600: allowed 0 to 500 ms" in err
    # The OpenSim trial has no analog channels: no EMG in Python, a data error asked.
    trial = walkcycle.read_trial(IK, grf=GRF)
    assert trial.analog == [] and trial.emg == []
    code, _, err = cli("muscles", "--data", IK, "--grf", GRF, check=False)
    assert code == 2
    with pytest.raises(walkcycle.BadDataError) as e:
        walkcycle.muscles(trial)
    assert str(e.value) in err
