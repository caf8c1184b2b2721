"""Named training budgets: ``smoke`` (seconds, tests), ``screen`` (the first third of ``short``, for
screening study arms), ``short`` (one CPU core, about 30 min), ``long`` (``short`` to 1,000,000 env
steps), ``paper`` (the paper's 80,000 episodes, Sec. V-A, for a cluster or GPU).

Every profile but ``smoke`` keeps snapshots of the model on the way (``snapshot_steps``): the points of
a training's validation curve.

A budget is fixed in environment steps (``total_steps``) or in episodes (``max_episodes``), never in
wall time, so the same profile and seed give the same amount of training on any machine.  The
SAC hyperparameters of Table II are the agent's config, not the profile's; a profile only scales what
must shrink for a short run (buffer, warm-up, checkpoint interval) and says so.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class TrainingProfile:
    """A training budget.

    Attributes:
        name: profile name (written into every manifest and results folder name).
        total_steps: env-step budget; training stops there (or at ``max_episodes``, whichever first).
        max_episodes: episode budget, or 0 for none.
        learning_starts: env steps of uniform-random actions before the first gradient step.
        buffer_size: replay capacity (Table II: 1e6).
        batch_size: minibatch (Table II: 256; smoke uses less to run in seconds).
        checkpoint_every: env steps between checkpoints (what an interruption can lose at most).
        log_every_episodes: episodes per row of the training log's rolling summaries.
        n_particles: particles of the training filter (2000 = the paper; smoke uses fewer).
        max_steps: episode step limit in training (300 = the paper; smoke uses fewer).
    """

    name: str
    total_steps: int
    max_episodes: int
    learning_starts: int
    buffer_size: int
    batch_size: int
    checkpoint_every: int
    log_every_episodes: int
    n_particles: int
    max_steps: int

    def __post_init__(self) -> None:
        for key, value in asdict(self).items():
            if key == "name":
                continue
            low = 0 if key in ("max_episodes", "learning_starts") else 1
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= low):
                raise ValueError(f"training profile {self.name!r}: {key}={value!r} must be an integer >= {low}")

    def to_dict(self) -> dict:
        return asdict(self)


#: Snapshot schedule (``snapshot_steps``): these first, then one every ``SNAPSHOT_EVERY`` up to
#: ``SNAPSHOT_COARSE_FROM``, then one every ``SNAPSHOT_COARSE_EVERY``.
FIRST_SNAPSHOTS = (50_000, 100_000, 150_000)
SNAPSHOT_EVERY = 100_000
SNAPSHOT_COARSE_FROM = 1_000_000
SNAPSHOT_COARSE_EVERY = 1_000_000


def snapshot_steps(profile: TrainingProfile) -> tuple[int, ...]:
    """The env steps at which a training under ``profile`` saves a snapshot of its model, all below its
    budget (the final model, ``model.zip``, is the curve's last point): 50k, 100k, 150k, then every
    100k to 1M (200k, 300k, ...), then every 1M (so `paper`'s 50M-step safety net means 58 snapshots,
    not 500).  None for ``smoke``, whose models prove plumbing only.

    Why fixed env steps, not fractions of the budget: a `short` and a `long` training of the same seed
    then share their first points, and every curve reads on one axis.

    Returns:
        Increasing env-step counts (int).
    """
    if profile.name == "smoke":
        return ()
    steps = list(FIRST_SNAPSHOTS)
    step = FIRST_SNAPSHOTS[-1]
    while step < profile.total_steps:
        step = (step // SNAPSHOT_EVERY + 1) * SNAPSHOT_EVERY if step < SNAPSHOT_COARSE_FROM else \
            step + SNAPSHOT_COARSE_EVERY
        steps.append(step)
    return tuple(s for s in steps if s < profile.total_steps)


PROFILES: dict[str, TrainingProfile] = {
    # Seconds: for tests only.  A few hundred steps of a small filter; proves the plumbing, not a policy.
    "smoke": TrainingProfile("smoke", total_steps=400, max_episodes=0, learning_starts=100, buffer_size=5_000,
                             batch_size=32, checkpoint_every=200, log_every_episodes=5, n_particles=300,
                             max_steps=40),
    # One CPU core for about 30 minutes: CIG-RL, the slowest agent, measured 87-93 env steps/s with the
    # lean SAC step (one gradient step each, the full 2000-particle filter, two trainings at once on
    # the 2-core machine; 75 with SB3's step) = 27-29 min; ~700 episodes on env1, about 1% of the
    # paper's 80,000.  The other agents' rates: docs/performance.md.
    "short": TrainingProfile("short", total_steps=150_000, max_episodes=0, learning_starts=5_000,
                             buffer_size=1_000_000, batch_size=256, checkpoint_every=10_000,
                             log_every_episodes=20, n_particles=2000, max_steps=300),
    # `short` with a budget of 50,000 env steps (everything else equal, so a `screen` training should be
    # the start of the `short` one of the same seed: SAC's updates do not depend on the budget at a
    # constant learning rate; not tested).  For screening study arms: the training SR of `short`
    # runs levels off after ~50k steps (docs/cig_rl_study.md).  ~1/3 of `short`'s time.
    "screen": TrainingProfile("screen", total_steps=50_000, max_episodes=0, learning_starts=5_000,
                              buffer_size=1_000_000, batch_size=256, checkpoint_every=10_000,
                              log_every_episodes=20, n_particles=2000, max_steps=300),
    # `short` with a budget of 1,000,000 env steps, every other setting equal: exploration and warm-up
    # are absolute env steps, so the first 150,000 steps explore as a `short` training does.  One core:
    # 16 min (AGDC) to 3.1 h (CIG-RL) per training (docs/performance.md).
    "long": TrainingProfile("long", total_steps=1_000_000, max_episodes=0, learning_starts=5_000,
                            buffer_size=1_000_000, batch_size=256, checkpoint_every=10_000,
                            log_every_episodes=20, n_particles=2000, max_steps=300),
    # The paper: 80,000 episodes (Sec. V-A); the step budget is only a safety net.
    "paper": TrainingProfile("paper", total_steps=50_000_000, max_episodes=80_000, learning_starts=10_000,
                             buffer_size=1_000_000, batch_size=256, checkpoint_every=100_000,
                             log_every_episodes=100, n_particles=2000, max_steps=300),
}


def get_profile(name: str) -> TrainingProfile:
    """The named profile; unknown names raise ValueError listing the known ones."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown training profile {name!r}: choose one of {', '.join(PROFILES)}") from None
