"""`armcosim tune`: the controller's gains searched with optuna for the least of a stated objective over
Monte Carlo draws of the plant, on Dask workers (docs/tuning.md)."""
