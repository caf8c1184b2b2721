"""Learned planners (the DRL methods of the CIG-RL paper).

One module per agent (``pc_dqn``, ``agdc``, ``aid_rl``, ``gmm_ig_rl``), or one package when the agent
has helpers of its own (``cig_rl/``: the agent, its SAC extension, curiosity, imitation;
``mvg_rddpg/``: the agent and its recurrent learner).  ``common/`` holds only what two or more agents
reuse: the gymnasium training environment over the shared simulator and particle filter, belief
encoders, reward pieces, SB3 glue, the DQN learner, training profiles and checkpoints.  Agents never
import each other, and use another planner (an expert, an exploration policy) through the registry.
This package is the only place torch is imported; ``import ste_bench`` never imports it.  Install
with ``pip install -e .[drl]``.
"""
