"""Simulation: the trial config, sensors, the end-point profile (eq. 22-24), the plant, the trial set-up, the
two engines (the Python reference loop and the compiled C++ loop) and the trial log."""
