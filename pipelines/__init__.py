"""Hydra entry points, one per DVC stage. Thin: compose the config, call ``more``, write outputs."""
