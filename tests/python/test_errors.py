"""Every bad input the CLI refuses with exit code 2 raises the matching Python
exception with the same message; no call crashes the interpreter."""

import re
import subprocess
import sys

import numpy as np
import pytest

import walkcycle
from conftest import ROOT, cli

IK = "data/opensim/subject01/subject01_walk_IK.mot"
TRIAL02 = "data/thesis/trial02.csv"


def csv(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def good_rows(n=30):
    return "".join(f"{i * 0.01},{20 - i * 0.5},{-20 + i * 1.5},{-60 + i * 2.5}\n"
                   for i in range(n))


def cases(tmp_path):
    """(CLI arguments, the Python call, the exception, the message matches exactly)."""
    header = "time_s,theta_deg,sigma_deg,phi_deg\n"
    nan = csv(tmp_path, "nan.csv", header + good_rows(12) + "0.5,nan,1,2\n")
    back = csv(tmp_path, "back.csv", header + good_rows(12) + "0.05,1,2,3\n")
    missing = csv(tmp_path, "missing.csv", "time_s,theta_deg,sigma_deg\n0,1,2\n")
    few = csv(tmp_path, "few.csv", header + good_rows(5))
    radians = csv(tmp_path, "radians.csv",
                  "time_s,theta_rad,sigma_rad,phi_rad\n" + good_rows(30))
    fake_mot = csv(tmp_path, "swing.mot", header + "0,1,2,3\n")
    fake_c3d = csv(tmp_path, "walk.c3d", "version=1\nendheader\n")
    E = walkcycle
    return [
        (["fit", "--data", "no/such.csv"], lambda: E.fit("no/such.csv"), E.BadDataError, True),
        (["fit", "--data", nan], lambda: E.fit(nan), E.BadDataError, True),
        (["diagnose", "--data", back], lambda: E.diagnose(back), E.BadDataError, True),
        (["fit", "--data", missing], lambda: E.fit(missing), E.BadDataError, True),
        (["fit", "--data", few], lambda: E.fit(few), E.BadDataError, True),
        (["fit", "--data", radians], lambda: E.fit(radians), E.ImplausibleDataError, True),
        (["diagnose", "--data", fake_mot], lambda: E.diagnose(fake_mot), E.BadDataError, True),
        (["fit", "--data", fake_c3d], lambda: E.fit(fake_c3d), E.BadDataError, True),
        (["fit", "--data", IK, "--swing", "9"], lambda: E.fit(IK, swing=9), E.BadDataError, True),
        (["inverse-dynamics", "--data", "no/such.csv"],
         lambda: E.inverse_dynamics("no/such.csv"), E.BadDataError, True),
        (["fit", "--data", TRIAL02, "--model", "/nonexistent/model.toml"],
         lambda: E.Model(file="/nonexistent/model.toml"), E.ModelFileError, True),
        (["fit", "--data", TRIAL02, "--preset", "nope"],
         lambda: E.Model(preset="nope"), E.ModelFileError, True),
        # Options: the same message, naming the keyword instead of the flag.
        (["fit", "--data", TRIAL02, "--free", "b9"],
         lambda: E.fit(TRIAL02, free="b9"), E.OptionError, False),
        (["fit", "--data", TRIAL02, "--add", "warp_drive"],
         lambda: E.fit(TRIAL02, add="warp_drive"), E.OptionError, False),
        (["fit", "--data", TRIAL02, "--added-mass", "shank:1@ankle"],
         lambda: E.fit(TRIAL02, added_mass=["shank:1@ankle"]), E.OptionError, False),
        (["fit", "--data", TRIAL02, "--method", "newton"],
         lambda: E.fit(TRIAL02, method="newton"), E.OptionError, False),
        (["fit", "--data", TRIAL02, "--max-seconds", "0"],
         lambda: E.fit(TRIAL02, max_seconds=0), E.OptionError, False),
        (["diagnose", "--data", TRIAL02, "--noise-deg", "-1"],
         lambda: E.diagnose(TRIAL02, noise_deg=-1.0), E.OptionError, False),
    ]


def strip_option(message):
    """The message without the option's name: `--free: x`, `free: x`,
    `options JSON: max_seconds: x` all give `x`."""
    message = re.sub(r"^options JSON: ", "", message)
    return re.sub(r"^(?:--)?[a-z][a-z_-]*: ", "", message)


def test_every_exit_2_case_raises_the_matching_exception_with_the_clis_message(tmp_path):
    for args, call, exc, exact in cases(tmp_path):
        code, _, err = cli(*args, check=False)
        assert code == 2, (args, err)
        message = err.strip().removeprefix("walkcycle: error: ")
        with pytest.raises(exc) as info:
            call()
        got = str(info.value)
        if exact:
            assert got == message, args
        else:
            assert strip_option(got) == strip_option(message), (args, got, message)
        assert isinstance(info.value, walkcycle.WalkcycleError)


def test_a_spent_budget_is_its_own_exception():
    code, _, err = cli("diagnose", "--data", TRIAL02, "--max-seconds", "0.001", check=False)
    assert code == 2 and "budget exhausted" in err
    with pytest.raises(walkcycle.BudgetExhaustedError, match="^budget exhausted after"):
        walkcycle.diagnose(TRIAL02, max_seconds=0.001)


FUZZ = r'''
import numpy as np, walkcycle
rng = np.random.default_rng(26)
E = walkcycle.WalkcycleError
def good(n=40):
    t = np.arange(n) * 0.01
    return [t, 0.3 - 0.4 * t, -0.3 + 1.2 * t, -1.0 + 2.5 * t]
def cases():
    for n in [0, 1, 5, 9, 10, 40]:
        yield good(n)
    for i in range(100):
        a = good(); k = rng.integers(4); j = rng.integers(40)
        a[k] = a[k].copy(); a[k][j] = [np.nan, np.inf, -np.inf, 1e308][i % 4]; yield a
    for i in range(40):
        a = good(); a[rng.integers(4)] = a[0][: rng.integers(0, 40)]; yield a
    for i in range(40):
        a = good(); a[0] = a[0].copy(); j = rng.integers(1, 40); a[0][j] = a[0][j - 1] - rng.random(); yield a
    for i in range(20):
        a = good(); a[rng.integers(4)] = np.float64(1.0); yield a          # 0-d
    for i in range(20):
        a = good(); a[rng.integers(4)] = np.zeros((2, 20, 3)); yield a     # 3-d
    for dtype in [np.int8, np.int64, np.float16, np.complex128, object, "U5", bool]:
        a = good(); a[1] = a[1].astype(dtype); yield a
    for bad in [None, "abc", [1, "x"], {"a": 1}, [[1, 2], [3]], object()]:
        a = good(); a[2] = bad; yield a
    for i in range(60):
        yield [rng.normal(size=rng.integers(8, 60)) * 10.0 ** rng.integers(-3, 4) for _ in range(4)]
n = ok = refused = 0
for a in cases():
    n += 1
    try:
        s = walkcycle.Swing.from_arrays(*a)
    except E:
        refused += 1
        continue
    for call in (lambda: walkcycle.fit(s, max_seconds=2),
                 lambda: walkcycle.inverse_dynamics(s),
                 lambda: walkcycle.diagnose(s, max_seconds=2)):
        try:
            r = call(); assert r.to_dict()["schema"]
        except E:
            pass
    ok += 1
# The native half refuses what the Python half would have converted.
from walkcycle import _walkcycle as native
for bad in [np.zeros((3, 3)), np.arange(20), [0.0] * 20, "x", None]:
    try:
        native.measurement_check("x", bad, bad, bad, bad)
        raise SystemExit("accepted " + repr(bad))
    except (E, TypeError):
        n += 1
        refused += 1
print(n, ok, refused)
'''


def test_malformed_arrays_never_crash_the_interpreter():
    # In a child process: a crash would be its exit status, not the test run's end.
    p = subprocess.run([sys.executable, "-c", FUZZ], cwd=ROOT, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    n, ok, refused = map(int, p.stdout.split())
    assert n >= 300 and refused >= 250, (n, ok, refused)
    assert ok >= 2  # the well-formed ones do run
