"""Bridge to the real rigs: safe serial drivers for the pressure regulators and the NDI Aurora.

Modules: :mod:`~hw_bridge.protocol` (regulator line protocol, see PROTOCOL.md),
:mod:`~hw_bridge.safety` (rig limits, the command gate), :mod:`~hw_bridge.regulator`
(``RegulatorDriver``), :mod:`~hw_bridge.ndi` (``AuroraTracker``), :mod:`~hw_bridge.errors`,
and :mod:`~hw_bridge.emulators` (both devices on pseudo-terminals, for tests).
Rig files live in ``hw_bridge/rigs/``; the reference Arduino sketch in ``hw_bridge/firmware/``.
"""
