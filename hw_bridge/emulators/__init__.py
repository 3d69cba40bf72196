"""Emulators of the rig's serial devices on pseudo-terminals, for tests without hardware (POSIX only)."""

from .ndi import AuroraEmulator, AuroraFaults, ReceivedNdiCommand
from .regulator import ReceivedCommand, RegulatorEmulator, RegulatorFaults

__all__ = ["AuroraEmulator", "AuroraFaults", "ReceivedNdiCommand", "RegulatorEmulator", "RegulatorFaults", "ReceivedCommand"]
