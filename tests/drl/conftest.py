"""DRL tests need the `drl` extra (torch, stable-baselines3, gymnasium), which `make install` and CI
install; without it they fail here at collection (pip install -e '.[drl]'), never skip silently."""

import gymnasium  # noqa: F401
import stable_baselines3  # noqa: F401
import torch  # noqa: F401
