"""Studies over many cases: the in-process API (:mod:`.evaluate`), sweeps and optimisation.

Importing this package imports nothing heavy; each module imports what it needs."""
