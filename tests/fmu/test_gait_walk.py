"""Issue 28: twenty steps of a designed walk through the FMU. `walkcycle gait
--out-model` writes the walk (V 1.2 m/s, S 0.6 m, F 0.9, A 20 deg: step time 0.5 s);
the FMU walks it from its String parameter model_file. Sampled at the same instant
of every step (mid-swing, 0.25 s after each toe-off), the state repeats and the hip
advances by S a step.

How closely: the toe-off resets the velocities every step, so only the toe-off
configuration carries over, and the double support maps its error δ to about λ δ
with |λ| > 1 for this walk (an open-loop, unstable fixed point; tests/gait_capi_walk.rs
measures λ). The fixed point's own ~1e-11 rad error therefore grows geometrically:
1e-6 rad holds over the first ten steps, 1e-4 rad over twenty.
"""

import json
import subprocess

import numpy as np
from fmpy import simulate_fmu

from conftest import CLI

STEPS = 20
STEP_TIME_S = 0.5
STEP_LENGTH_M = 0.6


def test_twenty_designed_steps_through_the_fmu_repeat(fmu_path, tmp_path):
    model = tmp_path / "walk.toml"
    out = subprocess.run(
        [str(CLI), "gait", "--speed", "1.2", "--step-length", "0.6", "--swing-fraction", "0.9",
         "--toe-off-angle-deg", "20", "--json", "--out-model", str(model)],
        check=True, capture_output=True, text=True,
    )
    walk = json.loads(out.stdout)["outcome"]["walk"]
    assert abs(walk["step_time_s"] - STEP_TIME_S) <= 1e-6 * STEP_TIME_S

    r = simulate_fmu(fmu_path, stop_time=STEPS * STEP_TIME_S, output_interval=0.25,
                     start_values={"model_file": str(model)})
    mid = r[np.isclose(r["time"] % STEP_TIME_S, 0.25)]
    assert len(mid) == STEPS
    assert np.all(mid["phase"] == 1), "mid-swing, knee locked (at 0.19 s), every step"
    assert np.array_equal(mid["step_count"], np.arange(STEPS)), "one step per S / V"
    q = np.column_stack([mid["theta"], mid["sigma"], mid["phi"]])
    qd = np.column_stack([mid["theta_dot"], mid["sigma_dot"], mid["phi_dot"]])
    drift = np.max(np.abs(q - q[0]), axis=1)
    drift_rate = np.max(np.abs(qd - qd[0]), axis=1)
    assert np.all(drift[:10] <= 1e-6), drift
    assert np.all(drift <= 1e-4), drift
    assert np.all(drift_rate[:10] <= 1e-5), drift_rate
    # The drift grows from step to step (the unstable fixed point), not at once.
    assert drift[-1] > drift[5]
    # The hip walks S a step at the designed speed.
    hip = mid["hip_x"] - mid["hip_x"][0]
    assert np.max(np.abs(hip - STEP_LENGTH_M * np.arange(STEPS))) <= 1e-4
    # The FMU books every step's losses; the muscles replace them.
    assert np.all(np.diff(mid["energy_lost"]) > 0)
