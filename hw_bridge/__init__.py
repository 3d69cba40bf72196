"""Bridge to the real rigs: the softenvs env backend over safe serial drivers (see README.md).

Modules: :mod:`~softenvs.hw.backend` (``HardwareBackend``, what ``gym.make(..., backend="hardware",
rig=FILE)`` uses), :mod:`~softenvs.hw.rig` (rig files), :mod:`~softenvs.hw.record` (crash-safe
canonical logs), :mod:`~softenvs.hw.emulate` (a whole rig on pseudo-terminals, poses from the
simulator), :mod:`~softenvs.hw.experiment` (the seeds' protocols), :mod:`~softenvs.hw.cli`
(``softenvs-hw``), :mod:`~softenvs.hw.protocol` (regulator line protocol, see PROTOCOL.md),
:mod:`~softenvs.hw.safety` (rig limits, the command gate), :mod:`~softenvs.hw.regulator`
(``RegulatorDriver``), :mod:`~softenvs.hw.ndi` (``AuroraTracker``), :mod:`~softenvs.hw.errors`,
and :mod:`~softenvs.hw.emulators` (both devices on pseudo-terminals, with faults).
Rig files live in ``hw_bridge/rigs/``; the reference Arduino sketch in ``hw_bridge/firmware/``.
"""
