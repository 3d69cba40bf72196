"""Effects of the trunk arm (kind "trunk"), one module each, registered by EFFECTS.md name."""

from . import dynamics, sensor_nonlinearity  # noqa: F401
