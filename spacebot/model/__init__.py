"""The robot model: parameters (Table I and assumed), the appendage (eq. 1-3, beam fitting), URDF writers,
the loaded robot and the registry of robots."""
