"""The FMI 3.0 Co-Simulation build of the walker (`cargo fmu --fmi3`): validation,
agreement with the FMI 2.0 FMU, early return at the impacts with and without Event
Mode, and bad use answered with the standard's status and a logged reason.

Expects target/fmu/WalkCycle-fmi3.fmu and target/fmu/WalkCycle.fmu (`cargo fmu
--fmi3`, `cargo fmu`; made here if missing) and the release CLI (the in-process
reference for the event times).
"""

import os
import pathlib
import re
import shutil
import subprocess

import numpy as np
import pytest
import fmpy
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU3 = pathlib.Path(os.environ.get("WALKCYCLE_FMU3", ROOT / "target" / "fmu" / "WalkCycle-fmi3.fmu"))

STEP_S = 0.01  # the master's communication step
STOP_S = 4.0
ANGLES = ["theta", "sigma", "phi", "theta_dot", "sigma_dot", "phi_dot"]
PHASE = {"swing": 0, "locked_swing": 1, "double_support": 2}


@pytest.fixture(scope="session")
def fmu3_path():
    if not FMU3.exists():
        subprocess.run(["cargo", "fmu", "--fmi3"], cwd=ROOT, check=True)
    return str(FMU3)


@pytest.fixture(scope="session")
def md3(fmu3_path):
    return read_model_description(fmu3_path)


@pytest.fixture(scope="session")
def unzipdir3(fmu3_path, tmp_path_factory):
    return extract(fmu3_path, unzipdir=str(tmp_path_factory.mktemp("fmu3")))


@pytest.fixture(scope="session")
def library_events(cli, tmp_path_factory):
    """(kind, t_s) of every event of the default walk to 4 s, run in one process."""
    _, js = cli(tmp_path_factory.mktemp("cli"), "--gait", "walk", "--steps", "6", "--sample-dt-s", "0.01")
    return [(e["kind"], e["t_s"]) for e in js["events"] if e["t_s"] <= STOP_S]


class Master:
    """A hand-written FMI 3.0 master around FMU3Slave; every message is kept."""

    def __init__(self, md, unzipdir, early_return=False, event_mode=False, token=None):
        self.md = md
        self.vrs = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.messages = []

        def log(_env, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self.fmu = FMU3Slave(
            guid=token or md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="walker3",
        )
        self.fmu.instantiate(eventModeUsed=event_mode, earlyReturnAllowed=early_return, logMessage=log)
        self.event_mode = event_mode

    def start(self):
        self.fmu.enterInitializationMode(startTime=0.0, stopTime=STOP_S)
        self.fmu.exitInitializationMode()
        if self.event_mode:  # Event Mode at the start: nothing to update, then step
            self.fmu.updateDiscreteStates()
            self.fmu.enterStepMode()
        return self

    def get(self, name):
        vr = [self.vrs[name]]
        ty = self.types[name]
        if ty == "Float64":
            return self.fmu.getFloat64(vr)[0]
        if ty == "Enumeration":
            return self.fmu.getInt64(vr)[0]
        return self.fmu.getInt32(vr)[0]

    def expect_error(self, call, *needles, status=3):
        n = len(self.messages)
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == status, e.value
        new = self.messages[n:]
        assert new, f"{e.value}: nothing was logged"
        for needle in needles:
            assert needle in new[-1][2], f"{needle!r} not in {new[-1][2]!r}"
        return new[-1][2]

    def close(self):
        self.fmu.freeInstance()


@pytest.fixture
def master(md3, unzipdir3):
    made = []

    def make(**kw):
        m = Master(md3, unzipdir3, **kw)
        made.append(m)
        return m

    yield make
    for m in made:
        m.close()


def walk(m):
    """Step at STEP_S to STOP_S; at each return, the outputs and what doStep said."""
    rows = []
    t = 0.0
    n = 0  # communication points of the regular grid passed
    while t < STOP_S - 1e-12:
        target = (n + 1) * STEP_S
        event, terminate, early, t_last = m.fmu.doStep(t, target - t)
        assert not terminate, f"the default walk ends before {STOP_S} s"
        row = {name: m.get(name) for name in ANGLES + ["phase", "step_count", "event_count"]}
        row.update(t=t_last, event=event, early=early)
        if event:
            m.fmu.enterEventMode()
            m.fmu.updateDiscreteStates()
            row["phase_after"] = m.get("phase")
            m.fmu.enterStepMode()
        rows.append(row)
        if not early:
            assert t_last == pytest.approx(target, abs=1e-12)
            n += 1
        t = t_last
    return rows


def test_the_fmi3_fmu_validates_and_has_the_fmi2_variables(fmu3_path, md3, md):
    assert validate_fmu(fmu3_path) == []
    assert md3.fmiVersion == "3.0"
    cs = md3.coSimulation
    assert cs.hasEventMode and cs.mightReturnEarlyFromDoStep
    v2 = {v.name: v.valueReference for v in md.modelVariables}
    v3 = {v.name: v.valueReference for v in md3.modelVariables if v.causality != "independent"}
    assert v3 == v2
    [time] = [v for v in md3.modelVariables if v.causality == "independent"]
    assert time.name == "time" and time.valueReference not in v2.values()


def test_the_binary_exports_every_function_of_the_fmi3_header(unzipdir3):
    if shutil.which("nm") is None:
        pytest.skip("nm is not installed")
    header = pathlib.Path(fmpy.__file__).parent / "c-code" / "fmi3Functions.h"
    declared = set(re.findall(r"#define (fmi3\w+)\s+fmi3FullName", header.read_text()))
    assert len(declared) > 70
    out = subprocess.run(
        ["nm", "-D", "--defined-only", f"{unzipdir3}/binaries/x86_64-linux/WalkCycle.so"],
        check=True, capture_output=True, text=True,
    ).stdout
    names = {line.split()[2] for line in out.splitlines() if len(line.split()) == 3}
    assert {n for n in names if n.startswith("fmi3")} == declared


def test_without_the_flags_the_fmi3_fmu_walks_as_the_fmi2_one(fmu3_path, fmu_path, md):
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    r3 = simulate_fmu(fmu3_path, stop_time=STOP_S, output_interval=STEP_S, output=outputs)
    r2 = simulate_fmu(fmu_path, stop_time=STOP_S, output_interval=STEP_S, output=outputs)
    assert len(r3) == len(r2) == round(STOP_S / STEP_S) + 1
    assert r2["step_count"][-1] >= 5, "4 s of walking: five heel strikes"
    for name in outputs:
        assert np.max(np.abs(r3[name] - r2[name])) <= 1e-9, name


def test_fmpy_with_early_return_samples_every_event_on_the_same_walk(fmu3_path, fmu_path, library_events):
    out = ["theta", "sigma", "phi", "event_count", "last_event_time"]
    r2 = simulate_fmu(fmu_path, stop_time=STOP_S, output_interval=STEP_S, output=out)
    for event_mode in (False, True):
        r3 = simulate_fmu(
            fmu3_path,
            stop_time=STOP_S,
            output_interval=STEP_S,
            output=out,
            early_return_allowed=True,
            use_event_mode=event_mode,
        )
        # Every event instant is a row of its own (with Event Mode twice: before and
        # after the impact), and the regular grid is the FMI 2.0 trajectory.
        t_events = np.array([t for _, t in library_events])
        for te in t_events:
            assert np.min(np.abs(r3["time"] - te)) <= 1e-9
        on_grid = np.isin(np.round(r3["time"], 9), np.round(r2["time"], 9))
        assert np.count_nonzero(on_grid) >= len(r2)
        extra = len(r3) - len(r2)
        assert extra == len(t_events) * (2 if event_mode else 1)
        _, first = np.unique(np.round(r3["time"][on_grid], 9), return_index=True)
        for name in ("theta", "sigma", "phi"):
            assert np.max(np.abs(r3[name][on_grid][first] - r2[name])) <= 1e-9, name


@pytest.mark.parametrize("event_mode", [False, True])
def test_with_early_return_a_master_sees_every_heel_strike_at_its_time(master, library_events, event_mode):
    rows = walk(master(early_return=True, event_mode=event_mode).start())
    strikes = [t for kind, t in library_events if kind == "heel_strike"]
    assert len(strikes) >= 5
    early = [r for r in rows if r["early"]]
    assert len(early) == len(library_events), "one early return per knee-lock, heel-strike, toe-off"
    for (kind, te), r in zip(library_events, early):
        assert abs(r["t"] - te) <= 1e-9, (kind, r["t"], te)
        if event_mode:
            # The step stops just before the impact: the phase is still the old one,
            # and fmi3UpdateDiscreteStates enters the next.
            assert r["event"]
            if kind == "heel_strike":
                assert (r["phase"], r["phase_after"]) == (PHASE["locked_swing"], PHASE["double_support"])
        else:
            assert not r["event"], "eventHandlingNeeded only when Event Mode is used"
            if kind == "heel_strike":
                assert r["phase"] == PHASE["double_support"]
    seen = [r["t"] for r in rows if r["early"] and (r["phase_after"] if event_mode else r["phase"]) == 2]
    assert np.max(np.abs(np.array(seen) - strikes)) <= 1e-9


def test_without_early_return_a_master_sees_a_heel_strike_up_to_one_step_late(master, library_events):
    rows = walk(master().start())
    assert not any(r["early"] or r["event"] for r in rows), "no early return without permission"
    strikes = [t for kind, t in library_events if kind == "heel_strike"]
    count = np.array([r["step_count"] for r in rows])
    seen = [rows[i]["t"] for i in np.nonzero(np.diff(count, prepend=0) > 0)[0]]
    delays = np.array(seen) - np.array(strikes)
    assert len(delays) == len(strikes)
    assert np.all(delays >= -1e-12) and np.all(delays <= STEP_S + 1e-12), delays
    assert np.max(delays) > 1e-3, "the communication grid misses the strikes by milliseconds"


def test_bad_use_gets_an_error_status_and_a_logged_reason(master, md3, unzipdir3):
    m = master()
    m.expect_error(lambda: m.fmu.doStep(0.0, STEP_S), "fmi3DoStep", "illegal call sequence", "Instantiated")
    m.start()
    m.expect_error(m.fmu.enterEventMode, "fmi3EnterEventMode", "eventModeUsed = false")
    m.expect_error(m.fmu.updateDiscreteStates, "fmi3UpdateDiscreteStates", "illegal call sequence", "Step Mode")
    m.expect_error(m.fmu.enterStepMode, "fmi3EnterStepMode", "illegal call sequence")
    m.expect_error(lambda: m.fmu.getInt32([m.vrs["impact_law"]]), "fmi3GetInt32", "Enumeration", "fmi3GetInt64")
    m.expect_error(lambda: m.fmu.getFloat64([12345]), "fmi3GetFloat64", "unknown value reference 12345")
    m.expect_error(lambda: m.fmu.doStep(0.5, STEP_S), "fmi3DoStep", "does not match")
    m.expect_error(m.fmu.exitInitializationMode, "fmi3ExitInitializationMode", "illegal call sequence")
    # Still usable after every refusal: the walk goes on.
    m.fmu.doStep(0.0, STEP_S)
    assert m.get("time") == pytest.approx(STEP_S, abs=1e-15)
    m.fmu.terminate()
    m.expect_error(lambda: m.fmu.doStep(STEP_S, STEP_S), "illegal call sequence", "Terminated")

    e = master(event_mode=True)
    e.fmu.enterInitializationMode(startTime=0.0)
    e.fmu.exitInitializationMode()
    e.expect_error(lambda: e.fmu.doStep(0.0, STEP_S), "fmi3DoStep", "Event Mode")

    with pytest.raises(Exception, match="Failed to instantiate"):
        Master(md3, unzipdir3, token="{00000000-0000-0000-0000-000000000000}")


def test_the_end_of_the_walk_is_terminate_simulation_not_a_crash(master):
    m = master(early_return=True)
    m.fmu.enterInitializationMode(startTime=0.0)
    m.fmu.setFloat64([m.vrs["sigma_dot0"]], [40.0])  # a violent swing that cannot walk
    m.fmu.exitInitializationMode()
    t = 0.0
    for _ in range(1000):
        _, terminate, early, t_last = m.fmu.doStep(t, STEP_S)
        if terminate:
            break
        t = t_last
    assert terminate, "the walk ends"
    text = m.expect_error(lambda: m.fmu.doStep(t_last, STEP_S), "the walk ended", "fmi3Terminate")
    assert "fmi2" not in text
    m.fmu.terminate()
