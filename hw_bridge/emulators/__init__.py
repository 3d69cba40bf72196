"""Emulators of the rig's devices (serial ones on pseudo-terminals, NatNet on loopback UDP), for tests without hardware (POSIX only)."""

from .natnet import NatNetEmulator, NatNetFaults
from .ndi import AuroraEmulator, AuroraFaults, ReceivedNdiCommand
from .regulator import ReceivedCommand, RegulatorEmulator, RegulatorFaults

__all__ = ["NatNetEmulator", "NatNetFaults", "AuroraEmulator", "AuroraFaults", "ReceivedNdiCommand", "RegulatorEmulator", "RegulatorFaults", "ReceivedCommand"]
