"""fqhma.compute: the keys' checks, results keyed by task whatever the executor, errors raised here."""
from __future__ import annotations

import math
import os

import pytest
from omegaconf import OmegaConf

from fqhma.compute import Compute, ComputeError, compute_params, executor
from fqhma.config import ConfigError


def _cfg(**kw):
    return OmegaConf.create({"compute": {"executor": "processes", "address": None, "n_jobs": 2, **kw}})


@pytest.mark.parametrize("kw,key", [({"executor": "ray"}, "compute.executor"), ({"n_jobs": 0}, "compute.n_jobs"),
                                    ({"n_jobs": 1.5}, "compute.n_jobs"), ({"address": ""}, "compute.address"),
                                    ({"address": "tcp://h:8786"}, "compute.address")])
def test_bad_keys_name_the_key(kw, key):
    with pytest.raises(ConfigError, match=key):
        compute_params(_cfg(**kw))


def test_good_keys():
    assert compute_params(_cfg()) == Compute("processes", None, 2)
    assert compute_params(_cfg(executor="dask", address="tcp://h:8786")) == Compute("dask", "tcp://h:8786", 2)


def _slow_square(x):
    """Later tasks finish first, so that completion order differs from task order."""
    import time

    time.sleep(0.05 * (5 - x % 5))
    return x * x, os.getpid()


def _fail_on_three(x):
    if x == 3:
        raise ValueError(f"task {x}: bad input")
    return x


EXECUTORS = [Compute("processes", None, 1), Compute("processes", None, 2)]
try:
    import distributed  # noqa: F401

    EXECUTORS += [Compute("dask", None, 2)]
except ImportError:
    pass


@pytest.mark.parametrize("compute", EXECUTORS, ids=lambda c: f"{c.executor}-{c.n_jobs}")
def test_results_keyed_by_task(compute):
    tasks = list(range(10))
    with executor(compute) as ex:
        got = dict(ex.imap_unordered(_slow_square, tasks))
        ordered = ex.map(math.sqrt, [float(t) for t in tasks])
        with pytest.raises(ValueError, match="task 3: bad input"):
            ex.map(_fail_on_three, tasks)
    assert {i: r[0] for i, r in got.items()} == {t: t * t for t in tasks}
    assert ordered == [math.sqrt(t) for t in tasks]
    pids = {r[1] for r in got.values()}
    assert (os.getpid() in pids) == (compute.executor == "processes" and compute.n_jobs == 1)


def test_one_task_runs_here():
    with executor(Compute("processes", None, 4), n_tasks=1) as ex:
        assert ex.map(_slow_square, [2]) == [(4, os.getpid())]


def test_unreachable_scheduler_names_the_address():
    pytest.importorskip("distributed")
    import socket

    import dask

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    s.close()  # nobody listens there now
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        with pytest.raises(ComputeError) as e:
            with executor(Compute("dask", address, 2)):
                pass
    assert address in str(e.value) and "\n" not in str(e.value)
