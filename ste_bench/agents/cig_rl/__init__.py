"""CIG-RL (the paper, Sec. IV): the agent (``agent``: method card, config, variants), its SAC extension
(``sac``: the curiosity reward through the replay buffer), the curiosity module (``curiosity``,
``curiosity_config``) and the labelled imitation variant (``imitation``: its labels and loss;
``imitation_sac``: its SAC and DAgger control).  Importing this package loads the agent only; torch is
imported when a model is built or loaded."""

from .agent import CIGRL, CIGRLConfig

# The planner's public path is the package's (as numpy's ``set_module`` does): results manifests record
# ``CIGRL.__module__:CIGRL`` as the planner's class, and they were written when the agent was one module.
CIGRL.__module__ = __name__

__all__ = ["CIGRL", "CIGRLConfig"]
