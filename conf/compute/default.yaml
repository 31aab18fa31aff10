# Where the per-sequence stages (extract, track) and the recogniser's tracker runs compute. None of these
# keys changes a result (outputs are byte-identical for any value), so no stage's DVC params list them.
executor: processes  # processes (a pool of spawned processes on this machine) | dask (dask.distributed: pip install -e ".[dask]")
address: null        # dask only: null starts a local cluster of n_jobs workers | a running scheduler, e.g. tcp://host:8786 (docs/scaling.md)
n_jobs: 2            # worker processes of the pool or of the local cluster (1: processes run in this process), >= 1
