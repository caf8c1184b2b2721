"""The learned planners' training protocol: its name and version, as manifests record them.

The protocol is defined once, in docs/learned_planners.md, section 1 (one boundary rule in training and
evaluation, the discrete-heading agents' heading mask, exploration in absolute env steps, the aligned
reward readings).  Every training manifest records ``"protocol": {"name": NAME, "version": VERSION}``.
A manifest without the key is read by what its agent config holds: a config with ``env_rules`` was
trained under version 1 (it was the protocol's first field), one without under version 0, the rules
before it (docs/learned_planners.md, section 1, "Before the protocol").
"""

from __future__ import annotations

NAME = "aligned"
VERSION = 1
#: The version of the rules before the protocol (no ``env_rules`` in the agent config).
BEFORE = 0


def record() -> dict:
    """What a new training manifest records under ``"protocol"``."""
    return {"name": NAME, "version": VERSION}


def version_of(manifest: dict | None = None, agent_config: dict | None = None) -> int:
    """The protocol version a training manifest (or the agent config a results folder records for its
    checkpoint) was trained under: the recorded one, else 1 with ``env_rules`` in the agent config and
    0 without."""
    recorded = (manifest or {}).get("protocol")
    if isinstance(recorded, dict) and isinstance(recorded.get("version"), int):
        return recorded["version"]
    config = agent_config if agent_config is not None else (manifest or {}).get("agent_config") or {}
    return VERSION if "env_rules" in config else BEFORE


__all__ = ["BEFORE", "NAME", "VERSION", "record", "version_of"]
