"""Fits and diagnoses of many files on a Dask ``distributed`` cluster.

Each file is one task: the worker runs the CLI batch's code on that file alone (the
shard that holds only it), and the client merges the rows as ``walkcycle merge``
does. The summary is therefore the very document ``walkcycle fit|diagnose --data
FILES --out-dir DIR`` writes as ``DIR/summary.json``, byte for byte, whichever
worker ran which file and whether a worker died on the way (Dask runs a lost task
again; the result does not depend on where it ran).

    >>> from distributed import Client, LocalCluster
    >>> import walkcycle.cohort
    >>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
    >>> out = walkcycle.cohort.diagnose(["cohort/*.csv"], client=client)
    >>> out.summary_json()           # == cohort-out/summary.json of the CLI
    >>> out.results["s01.diagnosis.json"]["verdict"]

On a cluster pass a client of ``dask_jobqueue.SLURMCluster`` or a Kubernetes
cluster: the workers need the ``walkcycle`` package and the files at the same paths.
Importing this module does not import Dask; the call does.
"""

from __future__ import annotations

import json
from typing import Iterable, Optional, Sequence, Union

from . import BatchResult, Model, _diagnose_options, _fit_options, _native, _native_model

__all__ = ["fit", "diagnose", "files"]


def files(paths: Union[str, Sequence[str]] = (), trials: Optional[str] = None) -> list:
    """The batch's file list as the CLI builds it: ``paths`` (files and quoted glob
    patterns, expanded in order, each file once) and then the files of a trial list
    (``trials.toml``, each with its added weight). Each item is a dict with ``path``,
    ``added_mass`` (and ``swing``)."""
    if isinstance(paths, str):
        paths = [paths]
    out = json.loads(_native.expand_inputs(list(paths))) if paths else []
    if trials is not None:
        out += json.loads(_native.trial_list(str(trials)))
    if not out:
        raise _native.OptionError(
            "the batch has no files: give paths or a trials list with trials")
    return out


def _one_file(kind: str, files_json: str, index: int, count: int,
              model: Optional[Model], options: str):
    """A task: the batch's shard that holds file ``index`` alone."""
    return _native.batch_shard(kind, files_json, index, count, _native_model(model), options,
                               None)


def _run(kind: str, paths, client, trials, model, options: str, retries: int) -> BatchResult:
    items = files(paths, trials)
    files_json = json.dumps(items)
    n = len(items)
    # The whole request is checked once, before any task: a misspelt parameter is an
    # error of the batch, not of every row (as in the CLI).
    if n:
        _native.batch_shard(kind, json.dumps([]), 0, 1, _native_model(model), options, None)
    futures = [
        client.submit(_one_file, kind, files_json, i, n, model, options, retries=retries,
                      pure=False)
        for i in range(n)
    ]
    outs = client.gather(futures)
    table = _native.merge_tables([t for t, _ in outs])
    documents = {name: text for _, docs in outs for name, text in docs}
    return BatchResult(table, documents)


def fit(paths: Union[str, Sequence[str]], client, free: Union[str, Iterable[str], None] = None,
        add: Union[str, Iterable[str], None] = None, *, trials: Optional[str] = None,
        model: Optional[Model] = None, method: str = "lm", added_mass: Iterable[str] = (),
        fix_initial_state: bool = False, anchor_toe_off: bool = False,
        accept_implausible: bool = False, time_offset_s: float = 0.0,
        max_seconds: float = 60.0, thesis_erratum: Iterable[str] = (),
        retries: int = 2) -> BatchResult:
    """Fit every file on the Dask ``client`` (a ``distributed.Client``): the CLI's
    ``walkcycle fit --data PATHS [--trials T] --out-dir DIR`` with the same options
    as :func:`walkcycle.fit`. Returns a :class:`walkcycle.BatchResult`: ``summary``
    (``summary_json()`` is ``DIR/summary.json`` byte for byte) and ``results`` (each
    file's fit document by its result name). A file that fails is reported in its
    row; the others still run. ``retries``: how often Dask reruns a task whose worker
    died."""
    options = _fit_options(free, add, method, added_mass, fix_initial_state, anchor_toe_off,
                           accept_implausible, time_offset_s, max_seconds, thesis_erratum)
    return _run("fit", paths, client, trials, model, options, retries)


def diagnose(paths: Union[str, Sequence[str]], client, stepwise: bool = False, *,
             trials: Optional[str] = None, model: Optional[Model] = None,
             added_mass: Iterable[str] = (), anchor_toe_off: bool = False,
             noise_deg: Optional[float] = None, filtered: bool = False,
             max_effects: Optional[int] = None, accept_implausible: bool = False,
             time_offset_s: float = 0.0, max_seconds: float = 60.0,
             thesis_erratum: Iterable[str] = (), thesis_walker: bool = False,
             retries: int = 2) -> BatchResult:
    """Diagnose every file on the Dask ``client``: the CLI's ``walkcycle diagnose
    --data PATHS --out-dir DIR`` with the options of :func:`walkcycle.diagnose`
    (``thesis_walker``: its ``--thesis-walker``). Returns a
    :class:`walkcycle.BatchResult` as :func:`fit` does."""
    options = _diagnose_options(stepwise, added_mass, anchor_toe_off, noise_deg, filtered,
                                max_effects, accept_implausible, time_offset_s, max_seconds,
                                thesis_erratum, thesis_walker)
    return _run("diagnose", paths, client, trials, model, options, retries)
