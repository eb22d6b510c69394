"""Parameter sweeps of the project's systems on Dask (scripts/sweep.py, docs/sweeps.md).

* ``spec``: the sweep file (TOML or YAML), validated against the system's FMUs, expanded into
  runs (grid x seeded random sample);
* ``metrics``: the registry of per-run figures (peak, rms, settling time, ...);
* ``runner``: one run = one ``fmu-master simulate`` process, its CSV turned into metrics;
* ``store``: one part file per finished run (resume), the final Parquet;
* ``engine``: serial, LocalCluster or a scheduler address; progress bar.
"""
