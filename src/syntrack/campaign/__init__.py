"""Campaigns beyond one process: a Monte Carlo study as chunks of runs (`chunks`), run by an
executor (`executor`: in this process, a LocalCluster of worker processes, or a running Dask
scheduler), each chunk's rows kept as one Parquet shard (`shards`), and the study put
together from its shards (`study`). Dask and pyarrow come from the optional `cluster` extra
and are imported only here, when a study uses them."""
