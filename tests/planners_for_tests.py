"""Tiny planners for the runner, records, evaluate and CLI tests (loaded by path as well)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ste_bench import Planner


@dataclass(frozen=True)
class ConstantHeadingConfig:
    """Attributes:
    heading: the heading returned at every step, rad.
    """

    heading: float = math.pi


class ConstantHeading(Planner):
    """Always the same heading (default pi: due -x), so a start near x_min leaves the area."""

    name = "constant_heading"
    config_class = ConstantHeadingConfig

    def __init__(self, **config):
        self.cfg = ConstantHeadingConfig(**config)

    def act(self, obs):
        return self.cfg.heading


class GoWest(Planner):
    """Heads -x with no config at all (exercises the path-loading route)."""

    name = "go_west"

    def act(self, obs):
        return math.pi


class Circler(Planner):
    """Turns by a random amount each step: stays mostly inside, uses the planner rng."""

    name = "circler"

    def reset(self, task, rng):
        super().reset(task, rng)
        self.h = 0.0

    def act(self, obs):
        self.h += 1.0 + 0.5 * self.rng.standard_normal()
        return self.h


class ReturnsNaNLater(Planner):
    """A valid heading first, NaN at the third decision."""

    name = "nan_later"

    def act(self, obs):
        return math.nan if obs.step >= 2 else 0.5


class ReturnsText(Planner):
    name = "returns_text"

    def act(self, obs):
        return "north"


@dataclass(frozen=True)
class InterruptAfterConfig:
    """Attributes:
    episodes: episodes that finish before the simulated Ctrl-C.
    """

    episodes: int = 2


class InterruptAfter(Circler):
    """Simulates Ctrl-C (KeyboardInterrupt) at the start of episode ``episodes + 1`` (in-process runs)."""

    name = "interrupt_after"
    config_class = InterruptAfterConfig

    def __init__(self, **config):
        self.cfg = InterruptAfterConfig(**config)
        self.n_reset = 0

    def reset(self, task, rng):
        self.n_reset += 1
        if self.n_reset > self.cfg.episodes:
            raise KeyboardInterrupt
        super().reset(task, rng)


class RaisesInAct(Planner):
    """``act`` raises RuntimeError at the first decision of every episode (also during the warm-up)."""

    name = "raises_in_act"

    def act(self, obs):
        raise RuntimeError("boom in act")


class ExitsInAct(Planner):
    """``act`` calls ``sys.exit(3)`` at the first decision of every episode (also during the warm-up)."""

    name = "exits_in_act"

    def act(self, obs):
        import sys

        sys.exit(3)


class SlowCircler(Circler):
    """A Circler that sleeps ``sleep_s`` per decision (for interrupting a run from outside)."""

    name = "slow_circler"

    def __init__(self, sleep_s: float = 0.05):
        self.sleep_s = sleep_s

    def act(self, obs):
        import time

        time.sleep(self.sleep_s)
        return super().act(obs)


class FailsOnScenario(Circler):
    """A Circler whose ``act`` raises on the one scenario that starts at x = ``fail_start_x`` (the start
    position identifies a frozen scenario), so the rows of the scenarios before it can be kept."""

    name = "fails_on_scenario"

    def __init__(self, fail_start_x: float = -1.0):
        self.fail_start_x = fail_start_x

    def act(self, obs):
        if abs(self.task.start[0] - self.fail_start_x) < 1e-9:
            raise RuntimeError("planted failure")
        return super().act(obs)


class KillsItsWorkerOnce(Circler):
    """A Circler that kills its own process (SIGKILL, as the OOM killer would) at the start of the
    scenario starting at x = ``kill_start_x``, only while ``marker`` does not exist: it creates the
    marker first, so the retried task runs through.  Its rows are a Circler's (same rng use)."""

    name = "kills_its_worker_once"

    def __init__(self, marker: str = "", kill_start_x: float = -1.0):
        self.marker, self.kill_start_x = marker, kill_start_x

    def reset(self, task, rng):
        super().reset(task, rng)
        import os
        import signal

        if abs(task.start[0] - self.kill_start_x) < 1e-9 and self.marker and not os.path.exists(self.marker):
            with open(self.marker, "w") as fh:
                fh.write(str(os.getpid()))
            os.kill(os.getpid(), signal.SIGKILL)


class CountsAttemptsAndFails(Circler):
    """A Circler that appends a line to ``log`` and raises at the start of the scenario starting at
    x = ``fail_start_x``: the log's length counts how often that episode was attempted."""

    name = "counts_attempts_and_fails"

    def __init__(self, log: str = "", fail_start_x: float = -1.0):
        self.log, self.fail_start_x = log, fail_start_x

    def reset(self, task, rng):
        super().reset(task, rng)
        if abs(task.start[0] - self.fail_start_x) < 1e-9:
            with open(self.log, "a") as fh:
                fh.write("attempt\n")
            raise RuntimeError("planted deterministic failure")
