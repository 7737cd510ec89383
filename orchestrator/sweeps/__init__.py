"""Parameter and Monte Carlo sweeps: sweep files, the Dask runner, the sweep figures."""
