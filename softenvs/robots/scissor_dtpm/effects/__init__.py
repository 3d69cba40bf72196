"""Effects of the scissor DTPM (kind "dtpm"), one module each, registered by EFFECTS.md name."""

from . import clearance, compliance, payload, quantization  # noqa: F401
