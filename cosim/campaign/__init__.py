"""Robustness campaigns: hundreds of walks under varied terrain, noise, pushes and
model errors, run on Dask (``dask.distributed``), resumable, with a report.

- ``cosim.campaign.spec``: the campaign file (TOML, ``data/campaigns/``), validated;
- ``cosim.campaign.factors``: the factors and how a set of values becomes a walk
  (and the ``softsole walk`` command that repeats it);
- ``cosim.campaign.design``: grid and Latin-hypercube samples, crossed with
  scenarios, modes and soles; run ids;
- ``cosim.campaign.runner``: serial, LocalCluster or an existing cluster;
- ``cosim.campaign.store``: ``runs.parquet``, one row per run, atomic rewrites;
- ``cosim.campaign.report``: ``campaign.md`` and PNGs (Wilson intervals,
  envelopes, paired mode comparison, every failure with its command);
- ``cosim.campaign.cli``: ``softsole campaign``.
"""
