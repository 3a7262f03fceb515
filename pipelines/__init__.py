"""Hydra entry points, one per DVC stage. Thin: compose the config, call ``more``, write outputs.

Importing the package registers the configs' own resolver: ``${basename:<path>}``, a path's last part
(``conf/cases/dir.yaml`` names its suite after its folder)."""

from pathlib import Path

from omegaconf import OmegaConf

OmegaConf.register_new_resolver("basename", lambda path: Path(str(path)).name, replace=True)
