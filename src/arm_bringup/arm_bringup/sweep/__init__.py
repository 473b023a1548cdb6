"""`arm sweep`: a study's runs on Dask, resumable, then one comparison built from their reports.

identity (what a run is, its hash) · ledger (what became of each run) · worker (one run on a worker) ·
driver (the cluster and the submission loop) · study (start to summary) · command (the command line).
"""
