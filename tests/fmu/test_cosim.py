"""The walker coupled with the knee-controller FMU: the controller FMU validates, the
walker's controller outputs follow its events, and the coupled run (fmpy's SSP
runner and a hand-written master) converges to the same walk run in one process
(the controller's law through the C ABI) as the communication step shrinks."""

import importlib.util
import pathlib

import numpy as np
import pytest
from conftest import Instance
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONTROLLER = ROOT / "target" / "fmu" / "KneeController.fmu"
LIBRARY = ROOT / "target" / "release" / "libwalkcycle.so"
T_END = 4.0

_spec = importlib.util.spec_from_file_location("walker_knee", ROOT / "fmu" / "ssp" / "walker_knee.py")
wk = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(wk)


@pytest.fixture(scope="session")
def controller_path(fmu_path):
    # `cargo fmu` (run by the fmu_path fixture if needed) writes both FMUs.
    assert CONTROLLER.exists(), "cargo fmu writes target/fmu/KneeController.fmu"
    return str(CONTROLLER)


@pytest.fixture(scope="session")
def ssp(fmu_path, controller_path, tmp_path_factory):
    return wk.build_ssp(tmp_path_factory.mktemp("ssp") / "WalkerKnee.ssp", fmu_path, controller_path)


def test_the_controller_fmu_validates_with_no_problem(controller_path):
    assert validate_fmu(controller_path) == []


def test_the_walker_tells_a_controller_its_phase_knee_and_events(fmu_path):
    names = ["knee_angle", "knee_rate", "sigma", "phi", "sigma_dot", "phi_dot", "phase",
             "swing_leg", "stance_leg", "last_event", "last_event_time"]
    r = simulate_fmu(fmu_path, stop_time=2.0, output_interval=1e-3, output=names)
    assert np.allclose(r["knee_angle"], r["sigma"] - r["phi"], atol=1e-12)
    assert np.allclose(r["knee_rate"], r["sigma_dot"] - r["phi_dot"], atol=1e-12)
    assert np.all(r["swing_leg"] == 1 - r["stance_leg"])
    # The phase entered at each event kind: knee_lock (0) -> locked swing (1),
    # heel_strike (1) -> double support (2), toe_off (2) -> swing (0).
    after = {0: 1, 1: 2, 2: 0}
    changed = np.flatnonzero(np.diff(r["last_event"]) != 0) + 1
    assert len(changed) >= 6, "two steps see knee-locks, heel strikes and toe-offs"
    for i in changed:
        assert r["phase"][i] == after[r["last_event"][i]], (r["time"][i], r["last_event"][i])
        assert r["time"][i - 1] < r["last_event_time"][i] <= r["time"][i] + 1e-12
    assert r["last_event"][0] == -1
    # Locked knee: straight and still.
    locked = r["phase"] == 1
    assert np.abs(r["knee_angle"][locked]).max() < 1e-9
    # The swing leg changes at the heel strikes only.
    swaps = np.flatnonzero(np.diff(r["swing_leg"]) != 0) + 1
    assert all(r["last_event"][i] == 1 for i in swaps)


def test_the_hand_written_master_converges_to_the_in_process_walk(fmu_path, controller_path):
    errors = {}
    for h in (0.01, 0.001):
        rows = wk.master(fmu_path, controller_path, h, T_END)
        reference = wk.in_process(LIBRARY, rows[:, 0])
        errors[h] = wk.coupling_error(rows, reference)
        # The controller ran through all its states, every step.
        assert set(rows[:, 7].astype(int)) == {0, 1, 2, 3}
    (a10, e10), (a1, e1) = errors[0.01], errors[0.001]
    # First order (torque held over each step): ten times smaller step, about ten
    # times smaller error.
    assert a1 < 6e-3 and e1 < 4e-4, errors
    assert a10 / a1 > 5 and e10 / e1 > 5, errors


def test_the_ssp_converges_to_the_in_process_walk_and_the_controller_matters(ssp):
    errors = {}
    for h in (0.005, 0.001):
        rows = wk.ssp_rows(wk.simulate_ssp(ssp, h, T_END), h, T_END)
        reference = wk.in_process(LIBRARY, rows[:, 0])
        errors[h] = wk.coupling_error(rows, reference)
    (a5, e5), (a1, e1) = errors[0.005], errors[0.001]
    assert a1 < 1e-2 and e1 < 6e-4, errors
    assert a5 / a1 > 3 and e5 / e1 > 3, errors
    # Without the controller the walk moves by far more than the coupling error at
    # 1 ms: the test would see a coupling that lost the torque.
    passive = wk.in_process(LIBRARY, rows[:, 0], {"max_torque_nm": 1e-12})
    same = passive[:, 4] == reference[:, 4]
    effect = np.abs(passive[same, 1:4] - reference[same, 1:4]).max()
    assert effect > 10 * a1, (effect, a1)


def test_an_ssp_with_a_missing_connection_is_refused_by_name(fmu_path, controller_path, tmp_path):
    text = wk.SSD.read_text()
    line = next(ln for ln in text.splitlines() if 'startConnector="tau_knee"' in ln)
    broken = wk.build_ssp(tmp_path / "broken.ssp", fmu_path, controller_path, text.replace(line, ""))
    with pytest.raises(wk.SspConnectionError, match=r"input walker\.tau_knee has no connection"):
        wk.simulate_ssp(broken, 0.01, 0.1)
    typo = text.replace('endConnector="knee_rate"', 'endConnector="knee_rates"')
    bad = wk.build_ssp(tmp_path / "typo.ssp", fmu_path, controller_path, typo)
    with pytest.raises(wk.SspConnectionError) as e:
        wk.check_connections(bad)
    assert "controller.knee_rates is not a connector" in str(e.value)
    assert "input controller.knee_rate has no connection" in str(e.value)


def test_the_controller_fmu_refuses_bad_use_with_a_logged_reason(controller_path, tmp_path):
    md = read_model_description(controller_path)
    unzipdir = extract(controller_path, unzipdir=str(tmp_path / "controller"))
    c = Instance(md, unzipdir, name="controller")
    try:
        c.expect_error(lambda: c.fmu.doStep(0.0, 0.01), "not allowed in state Instantiated")
        c.start()
        c.expect_error(lambda: c.set(phase=5), "phase = 5 is not a walker phase")
        c.expect_error(lambda: c.set(knee_rate=float("nan")), "input knee_rate = NaN is not a finite number")
        c.expect_error(lambda: c.set(max_torque=1.0), "max_torque is a fixed parameter")
        c.expect_error(lambda: c.set(tau_knee=1.0), "tau_knee is an output")
        c.expect_error(lambda: c.fmu.doStep(0.5, 0.01), "is not the instance's time 0")
        # Still usable: the law at a late-swing input.
        c.set(knee_angle=0.6, knee_rate=-2.0, phase=0)
        tau, state = c.get("tau_knee", "state")
        assert state == 2 and tau == pytest.approx(-1.0 * 0.6 - 0.1 * -2.0)
    finally:
        c.close()
    bad = Instance(md, unzipdir, name="controller2")
    try:
        bad.fmu.setupExperiment(startTime=0.0)
        bad.fmu.enterInitializationMode()
        bad.expect_error(lambda: bad.set(late_swing_damping=-1.0), "late_swing_damping = -1", "[0, 100]")
    finally:
        bad.close()
