"""Monte Carlo robustness studies: N runs of a scenario with sampled parameters.

sampling  the --vary specs (`Variation`), the run seeds and each run's sampled values
packing   sampled values as simulate_batch's arrays or one run's objects; replay --set lines
rows      runs.csv's columns, a batch's rows computed together, the one formatter of rows
study     the study streamed to runs.csv chunk by chunk; --record-sample's samples.csv
summary   the summary computed from the written rows; runs.csv read back
Here: the public names of a study, each imported from the module that defines it.
"""

from syntrack.montecarlo.packing import check_first_run, pack_runs, replay_overrides, run_components
from syntrack.montecarlo.rows import RESULT_COLUMNS, columns, csv_header, csv_lines
from syntrack.montecarlo.sampling import (
    Variation,
    parse_variation,
    run_seed,
    run_seeds,
    sample_values,
    sampled_rows,
    variable_keys,
)
from syntrack.montecarlo.study import (
    FIRST_CHUNK_RUNS,
    check_runs,
    chunk_values,
    record_samples,
    run_study,
    sampled_runs,
    simulate_probe,
)
from syntrack.montecarlo.summary import read_rows, summarize

__all__ = [
    "FIRST_CHUNK_RUNS", "RESULT_COLUMNS", "Variation", "check_first_run", "check_runs",
    "chunk_values", "columns", "csv_header", "csv_lines", "pack_runs", "parse_variation",
    "read_rows", "record_samples", "replay_overrides", "run_components", "run_seed",
    "run_seeds", "sample_values", "sampled_rows", "sampled_runs", "simulate_probe",
    "run_study", "summarize", "variable_keys",
]
