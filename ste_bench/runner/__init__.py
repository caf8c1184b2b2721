"""The runner: one episode (``episode``), results on disk (``records``), parallel evaluation
(``evaluate``).  Submodules are imported on use so ``import ste_bench`` stays light."""
