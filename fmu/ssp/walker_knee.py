"""The walker coupled with the knee controller, three ways.

- ``build_ssp`` packs SystemStructure.ssd and the two FMUs into an SSP archive, and
  ``simulate_ssp`` runs it with ``fmpy.ssp.simulate_ssp`` after ``check_connections``
  (fmpy itself runs an SSP whose input is left unconnected, holding it at 0).
- ``master`` is a hand-written master (Gauss-Seidel): at each communication point it
  reads the walker's knee angle, knee rate and phase, passes them to the controller,
  reads the knee torque and holds it on the walker over the next step.
- ``in_process`` runs the same controller in one process through the C ABI
  (``wc_model_set_knee_controller``): its law is evaluated at every right-hand-side
  evaluation of the walker's integrator, the limit of the coupling as the step shrinks.

Needs fmpy; the FMUs and the C library come from ``cargo fmu``
(target/fmu/WalkCycle.fmu, target/fmu/KneeController.fmu, target/release/libwalkcycle.so).
"""

import ctypes
import json
import pathlib
import xml.etree.ElementTree as ET
import zipfile

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
SSD = HERE / "SystemStructure.ssd"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
RESOURCES = {"walker": "resources/WalkCycle.fmu", "controller": "resources/KneeController.fmu"}


class SspConnectionError(ValueError):
    """An SSP whose connections leave an input undriven or name a connector that does not exist."""


def build_ssp(out, walker_fmu, controller_fmu, ssd_text=None):
    """Write the SSP archive ``out``: SystemStructure.ssd (``ssd_text``, default the
    repository's) and both FMUs under resources/."""
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", SSD.read_text() if ssd_text is None else ssd_text)
        z.write(walker_fmu, RESOURCES["walker"])
        z.write(controller_fmu, RESOURCES["controller"])
    return str(out)


def check_connections(ssp):
    """Raise SspConnectionError unless every connection runs from an existing output
    connector to an existing input connector and every input is driven by exactly one."""
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    system = root.find("ssd:System", NS)
    kinds = {}
    for component in system.findall("ssd:Elements/ssd:Component", NS):
        for c in component.findall("ssd:Connectors/ssd:Connector", NS):
            kinds[(component.get("name"), c.get("name"))] = c.get("kind")
    drivers = {}
    problems = []
    for k, c in enumerate(system.findall("ssd:Connections/ssd:Connection", NS), 1):
        start = (c.get("startElement"), c.get("startConnector"))
        end = (c.get("endElement"), c.get("endConnector"))
        for role, key, wanted in (("start", start, "output"), ("end", end, "input")):
            kind = kinds.get(key)
            if kind is None:
                problems.append(f"connection {k}: its {role} {key[0]}.{key[1]} is not a connector of a component")
            elif kind != wanted:
                problems.append(f"connection {k}: its {role} {key[0]}.{key[1]} is an {kind}, not an {wanted}")
        drivers.setdefault(end, []).append(start)
    for key, kind in kinds.items():
        if kind != "input":
            continue
        n = len(drivers.get(key, []))
        if n == 0:
            problems.append(
                f"input {key[0]}.{key[1]} has no connection (fmpy.ssp.simulate_ssp would hold it at 0)"
            )
        elif n > 1:
            problems.append(f"input {key[0]}.{key[1]} is driven by {n} connections")
    if problems:
        raise SspConnectionError(f"{ssp}: SystemStructure.ssd: " + "; ".join(problems))


def simulate_ssp(ssp, step, stop_time):
    """The SSP run by fmpy (checked first): a structured array with time and every
    connector, e.g. ``walker.theta``, ``controller.tau_knee``. fmpy steps every FMU
    from the same point (Jacobi) with the inputs of the step before, and records a
    row after the step: the values in the row at ``time`` are those at time + step."""
    from fmpy.ssp.simulation import simulate_ssp as fmpy_simulate_ssp

    check_connections(ssp)
    return fmpy_simulate_ssp(ssp, stop_time=stop_time, step_size=step)


def ssp_rows(result, step, stop_time):
    """``simulate_ssp``'s result as ``master``'s first six columns, at the times the
    values hold (time + step), up to ``stop_time``."""
    t = result["time"] + step
    keep = t <= stop_time * (1 + 1e-12)
    columns = [t] + [result["walker." + n] for n in ("theta", "sigma", "phi", "phase", "last_event_time")]
    return np.column_stack(columns)[keep]


class _Slave:
    """One FMU instance, started at t = 0, with its variables by name."""

    def __init__(self, fmu, name, **reals):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        md = read_model_description(fmu)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.dir = extract(fmu)
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for n, x in reals.items():
            self.fmu.setReal([self.vr[n]], [x])
        self.fmu.exitInitializationMode()

    def reals(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self):
        import shutil

        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def master(walker_fmu, controller_fmu, step, stop_time, controller_params=None):
    """Gauss-Seidel coupling at a fixed communication step: rows of (t, theta, sigma,
    phi, phase, last_event_time, tau_knee, state) at every communication point."""
    walker = _Slave(walker_fmu, "walker")
    controller = _Slave(controller_fmu, "controller", **(controller_params or {}))
    w, c = walker.vr, controller.vr
    rows = []
    n = round(stop_time / step)
    try:
        for k in range(n + 1):
            t = k * step
            angle, rate, theta, sigma, phi, t_event = walker.reals(
                "knee_angle", "knee_rate", "theta", "sigma", "phi", "last_event_time"
            )
            (phase,) = walker.fmu.getInteger([w["phase"]])
            controller.fmu.setReal([c["knee_angle"], c["knee_rate"]], [angle, rate])
            controller.fmu.setInteger([c["phase"]], [phase])
            (tau,) = controller.reals("tau_knee")
            (state,) = controller.fmu.getInteger([c["state"]])
            rows.append((t, theta, sigma, phi, phase, t_event, tau, state))
            if k == n:
                break
            walker.fmu.setReal([w["tau_knee"]], [tau])
            walker.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            controller.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    finally:
        controller.close()
        walker.close()
    return np.array(rows)


class WcState(ctypes.Structure):
    """struct WcState of include/walkcycle.h."""

    _fields_ = [
        ("t", ctypes.c_double),
        ("phase", ctypes.c_int),
        ("stance_leg", ctypes.c_int),
        ("q", ctypes.c_double * 3),
        ("qdot", ctypes.c_double * 3),
        ("alpha", ctypes.c_double),
        ("energy", ctypes.c_double),
        ("kinetic_energy", ctypes.c_double),
        ("potential_energy", ctypes.c_double),
        ("energy_lost", ctypes.c_double),
        ("knee_lock_loss", ctypes.c_double),
        ("heel_strike_loss", ctypes.c_double),
        ("viscous_loss", ctypes.c_double),
        ("input_work", ctypes.c_double),
        ("muscle_work", ctypes.c_double),
        ("hip", ctypes.c_double * 2),
        ("heel", ctypes.c_double * 2),
        ("toe", ctypes.c_double * 2),
        ("step_count", ctypes.c_int),
        ("swing_leg", ctypes.c_int),
        ("knee_angle", ctypes.c_double),
        ("knee_rate", ctypes.c_double),
        ("last_event", ctypes.c_int),
        ("last_event_t", ctypes.c_double),
    ]


def in_process(library, times, controller_params=None):
    """The same walk in one process through the C ABI, the controller's law at every
    right-hand-side evaluation: rows of (t, theta, sigma, phi, phase, last_event_t) at
    ``times`` (ascending), as ``master``'s first six columns."""
    lib = ctypes.CDLL(str(library))
    lib.wc_model_new.restype = ctypes.c_void_p
    lib.wc_model_free.argtypes = [ctypes.c_void_p]
    lib.wc_model_set_knee_controller.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
    lib.wc_model_advance.argtypes = [ctypes.c_void_p, ctypes.c_double]
    lib.wc_model_get_state.argtypes = [ctypes.c_void_p, ctypes.POINTER(WcState)]
    lib.wc_last_error_message.restype = ctypes.c_char_p
    model = lib.wc_model_new()

    def check(rc):
        if rc != 0:
            raise RuntimeError(lib.wc_last_error_message().decode())

    try:
        check(lib.wc_model_set_knee_controller(model, json.dumps(controller_params or {}).encode()))
        rows, state = [], WcState()
        for t in times:
            check(lib.wc_model_get_state(model, ctypes.byref(state)))
            if t > state.t:
                check(lib.wc_model_advance(model, t - state.t))
                check(lib.wc_model_get_state(model, ctypes.byref(state)))
            rows.append((state.t, *state.q, state.phase, state.last_event_t))
        return np.array(rows)
    finally:
        lib.wc_model_free(model)


def event_times(rows):
    """The times of the events a run's rows saw (last_event_time as it changes)."""
    t_event = rows[:, 5]
    return np.unique(t_event[t_event > 0])


def coupling_error(rows, reference):
    """How far a coupled run is from the in-process one at the same times: the largest
    angle difference (rad) where both are in the same phase (an event shifted by the
    coupling would otherwise count the jump across it), and the largest event-time
    difference (s)."""
    same = rows[:, 4] == reference[:, 4]
    angles = np.abs(rows[same, 1:4] - reference[same, 1:4]).max()
    a, b = event_times(rows), event_times(reference)
    if len(a) != len(b):
        raise AssertionError(f"{len(a)} events coupled, {len(b)} in process")
    return angles, np.abs(a - b).max()
