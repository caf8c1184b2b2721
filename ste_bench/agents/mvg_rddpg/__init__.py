"""MVG-RDDPG (Park et al.): the agent (``agent``: method card, config, encoder, reward) and its
recurrent DDPG learner (``recurrent``: sequence replay, GRU actor and critic).  Importing this package
loads the agent only; torch is imported when a model is built or loaded."""

from .agent import MVGRDDPG, MVGRDDPGConfig

# The planner's public path is the package's (as numpy's ``set_module`` does): results manifests record
# ``MVGRDDPG.__module__:MVGRDDPG`` as the planner's class, and they were written when the agent was one module.
MVGRDDPG.__module__ = __name__

__all__ = ["MVGRDDPG", "MVGRDDPGConfig"]
