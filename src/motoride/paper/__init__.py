"""Studies built on the simulator: the paper's castor-angle study and sweeps."""
