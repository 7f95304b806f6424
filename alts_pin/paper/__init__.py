"""The paper wing: the paper's tasks, its Sec. V sweeps, their tables and figures.

`presets` (the paper's tasks), `reference` (the exact minimum-acceleration reference and the
optimum bound of eq. 31), `grid` (what a sweep runs), `runs` (the resumable runs.jsonl store),
`sweep` (joblib / Dask), `tables`, `figures` and `reproduce` (all of it for one grid). A run is a
pure function of its settings, so an interrupted and resumed sweep writes the same tables, bit
for bit, as an uninterrupted one. See docs/reproduction.md.
"""

# No imports here: `import alts_pin` loads `paper.presets` only, and a sweep's tools (joblib,
# matplotlib) load with the modules that use them.
