"""Seed 003 (kirigami-sensorised trunk arm): ``Arch1`` (MLP + low-pass filters) and ``Arch2``
(LSTM + dropout + FC) from the 12 strip voltages to the 9 configuration parameters."""

from .model import Arch1, Arch2, log_arrays, rmse_mm

__all__ = ["Arch1", "Arch2", "log_arrays", "rmse_mm"]
