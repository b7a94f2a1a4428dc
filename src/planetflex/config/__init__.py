"""Input models (pydantic, strict and frozen) and TOML reading/writing."""

from planetflex.atomic import write_text_atomic
from planetflex.config.io import config_to_toml, load_config
from planetflex.config.model import Config

__all__ = ["Config", "config_to_toml", "load_config", "write_text_atomic"]
