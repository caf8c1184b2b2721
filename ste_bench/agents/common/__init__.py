"""What two or more learned planners share.  Without torch: ``sb3_planner`` (the learned-planner base),
``configs``, ``actions``, ``profiles``, ``encoders``, ``rewards``, ``checkpoint``, ``binding`` (a
checkpoint's config, results label and folder); with gymnasium: ``env``; with torch: ``dqn`` (the DQN
baselines' learner) and ``training``.  What serves one agent only lives in that agent's package
(``agents/cig_rl/``, ``agents/mvg_rddpg/``)."""
