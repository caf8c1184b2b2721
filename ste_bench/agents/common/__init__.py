"""Shared DRL machinery.  Without torch: ``profiles``, ``encoders``, ``rewards``, ``curiosity_config``,
``checkpoint``; with gymnasium: ``env``;
with torch: ``curiosity``, ``sac_curiosity``, ``training``."""
