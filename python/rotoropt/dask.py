"""rotoropt's studies on a Dask cluster: a sweep's cases and a several-starts
optimisation's starts, each a task, with the results the command line gives.

A task gets the problem's text, not its path, so workers need not see the client's
files; the several starts' run directories are written by the workers and merged by the
client, so ``out`` must be on a file system both see (as it is for a ``LocalCluster``,
and on a cluster's shared file system).
"""

import json
import os
import shutil

from . import _rotoropt, source, sweep_arguments


def _sweep_case(arguments, index):
    """One case's result (runs on a worker)."""
    return _rotoropt.sweep_case(arguments, index)


def sweep(problem, vary, values, client, **options):
    """``rotoropt sweep PROBLEM --vary VARY --over VALUES --json`` with each case a task on
    the Dask ``client``: the same dictionary, case for case. ``values`` a list of numbers
    or the ``--over`` text; ``options`` those of :func:`rotoropt.sweep`."""
    arguments = sweep_arguments(problem, vary, values, **options)
    header, count = _rotoropt.sweep_header(arguments)
    futures = client.map(_sweep_case, [arguments] * count, range(count), pure=False)
    result = json.loads(header)
    result["cases"] = [json.loads(case) for case in client.gather(futures)]
    return result


def _start(text, name, directory, starts, k, force):
    """Start ``k`` (from 1) of ``starts``, as the study's shard k/starts (on a worker)."""
    _rotoropt.optimize_starts_shard(text, name, directory, force, starts, k, starts)
    return directory


def optimize_starts(problem, out, starts, client, *, force=False):
    """``rotoropt optimize PROBLEM --starts N --out OUT`` with each start a task on the Dask
    ``client``: each runs as shard k/N of the study into ``OUT.shards/k`` beside ``out``,
    then the client merges them into ``out`` as ``rotoropt merge`` does (every
    ``start-K`` run directory and the comparison) and removes the shards. Returns
    ``comparison.json``, the same as ``optimize --starts`` gives."""
    text, name = source(problem)
    out = os.fspath(out)
    dirs = [os.fspath(_rotoropt.shard_dir(out, k)) for k in range(1, starts + 1)]
    futures = client.map(
        _start, [text] * starts, [name] * starts, dirs, [starts] * starts,
        range(1, starts + 1), [force] * starts, pure=False,
    )
    done = client.gather(futures)
    comparison = json.loads(_rotoropt.merge_starts(done, out, force))
    shutil.rmtree(os.path.dirname(dirs[0]), ignore_errors=True)
    return comparison
