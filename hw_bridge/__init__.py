"""Bridge to the real rigs: the softenvs env backend over safe serial drivers (see README.md).

Modules: :mod:`~hw_bridge.backend` (``HardwareBackend``, what ``gym.make(..., backend="hardware",
rig=FILE)`` uses), :mod:`~hw_bridge.rig` (rig files), :mod:`~hw_bridge.record` (crash-safe
canonical logs), :mod:`~hw_bridge.emulate` (a whole rig on pseudo-terminals, poses from the
simulator), :mod:`~hw_bridge.experiment` (the seeds' protocols), :mod:`~hw_bridge.cli`
(``softenvs-hw``), :mod:`~hw_bridge.protocol` (regulator line protocol, see PROTOCOL.md),
:mod:`~hw_bridge.safety` (rig limits, the command gate), :mod:`~hw_bridge.regulator`
(``RegulatorDriver``), :mod:`~hw_bridge.ndi` (``AuroraTracker``), :mod:`~hw_bridge.errors`,
and :mod:`~hw_bridge.emulators` (both devices on pseudo-terminals, with faults).
Rig files live in ``hw_bridge/rigs/``; the reference Arduino sketch in ``hw_bridge/firmware/``.
"""
