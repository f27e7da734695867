"""`syntrack tune`: robust gain tuning by CMA-ES over batches of simulations.

One concept a module: space (gains <-> CMA-ES coordinates), generation (common random numbers,
one batched call a generation), objective (metrics, statistics, constraints, ranking), search
(the pycma ask/tell loop, stopping, the final choice), certificate (Clopper-Pearson, bootstrap),
validation (the held-out check), pipeline (a whole tune) and report (the output files).
"""
