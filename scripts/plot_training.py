"""Plot training curves (paper Figs. 5 and 7) of one or more training folders.

Usage: python scripts/plot_training.py OUT.png LABEL=results/train/env1/cig_rl/short-seed0 [LABEL=DIR ...]
"""

from __future__ import annotations

import sys

from ste_bench.report.training_curves import load_training_log, plot_training_curves

if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    logs = {}
    for item in sys.argv[2:]:
        label, _, path = item.partition("=")
        logs[label] = load_training_log(path or label)
    print(plot_training_curves(logs, sys.argv[1]))
