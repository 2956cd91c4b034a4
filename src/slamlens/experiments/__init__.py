"""Reproduction of the papers' experiments: run specs executed in parallel (or on Dask) with caching, and the
tables writer that prints the published numbers beside ours."""
