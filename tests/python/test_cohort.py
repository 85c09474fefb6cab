"""walkcycle.cohort on a Dask LocalCluster gives the CLI batch's summary.json byte for
byte, also when a worker is killed during the run."""

import os
import shutil
import signal
import threading
import time

import numpy as np
import pytest

import walkcycle
import walkcycle.cohort

distributed = pytest.importorskip("distributed")
from conftest import ROOT, cli  # noqa: E402


@pytest.fixture(scope="module")
def cohort_files(tmp_path_factory):
    """24 swings: the thesis's five trials, the C3D's and the OpenSim trial's complete
    swings, and the thesis trials with a small deterministic tremor added; and one
    file that does not exist (its row reports it)."""
    d = tmp_path_factory.mktemp("cohort")
    for i in (2, 5, 9, 12, 17):
        shutil.copy(ROOT / f"data/thesis/trial{i:02}.csv", d / f"thesis{i:02}.csv")
    trials = [walkcycle.read_trial(ROOT / "data/c3d/Vicon_analysis.c3d"),
              walkcycle.read_trial(ROOT / "data/opensim/subject01/subject01_walk_IK.mot",
                                   grf=ROOT / "data/opensim/subject01/subject01_walk_grf.mot")]
    for k, trial in enumerate(trials):
        for s in trial.complete_swings():
            s.to_csv(d / f"lab{k}-swing{s.number}.csv")
    rng = np.random.default_rng(7)
    for i in (2, 5, 9, 12, 17):
        for rep in range(2):
            src = (ROOT / f"data/thesis/trial{i:02}.csv").read_text().splitlines()
            head, rows = src[0], [list(map(float, r.split(","))) for r in src[1:]]
            cols = head.split(",")
            for r in rows:
                for c, name in enumerate(cols):
                    if name != "time_s":
                        r[c] += 0.05 * rng.standard_normal()
            text = head + "\n" + "".join(",".join(repr(x) for x in r) + "\n" for r in rows)
            (d / f"tremor{i:02}-{rep}.csv").write_text(text)
    files = sorted(str(p) for p in d.glob("*.csv"))
    assert len(files) >= 20
    return files + [str(d / "missing.csv")]


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def cli_summary(tmp_path, kind, files, *flags):
    out = tmp_path / kind
    code, _, err = cli(kind, "--data", *files, "--out-dir", out, *flags, check=False)
    assert code == 1, err  # the missing file's row failed, the others ran
    return out


def test_cohort_fit_is_the_cli_batch_byte_for_byte(tmp_path, cohort_files, client):
    out = cli_summary(tmp_path, "fit", cohort_files, "--free", "b3")
    got = walkcycle.cohort.fit(cohort_files, client=client, free="b3")
    assert got.summary_json() == (out / "summary.json").read_text()
    assert got.summary_csv() == (out / "summary.csv").read_text()
    rows = got.summary["rows"]
    assert len(rows) == len(cohort_files) and rows[-1]["status"] == "error"
    assert "missing.csv" in rows[-1]["error"]
    for name, doc in got.results.items():
        assert doc == __import__("json").loads((out / name).read_text()), name


def test_a_worker_killed_during_the_run_still_gives_the_same_summary(tmp_path, cohort_files,
                                                                     client):
    out = cli_summary(tmp_path, "fit", cohort_files, "--add", "knee_viscosity")
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    killed = threading.Event()

    def kill_when_running():
        # Once the first task has started on the cluster, end a worker hard.
        deadline = time.time() + 60
        while time.time() < deadline and not any(client.processing().values()):
            time.sleep(0.01)
        os.kill(victim, signal.SIGKILL)
        killed.set()

    t = threading.Thread(target=kill_when_running)
    t.start()
    got = walkcycle.cohort.fit(cohort_files, client=client, add="knee_viscosity")
    t.join()
    assert killed.is_set()
    assert victim not in client.run(os.getpid).values()
    assert got.summary_json() == (out / "summary.json").read_text()


def test_cohort_diagnose_matches_the_cli(tmp_path, cohort_files, client):
    files = cohort_files[:3] + cohort_files[-1:]
    out = cli_summary(tmp_path, "diagnose", files)
    got = walkcycle.cohort.diagnose(files, client=client)
    assert got.summary_json() == (out / "summary.json").read_text()


def test_a_misspelt_option_stops_the_cohort_before_any_task(cohort_files, client):
    with pytest.raises(walkcycle.OptionError, match="unknown parameter 'b9'"):
        walkcycle.cohort.fit(cohort_files, client=client, free="b9")
