"""ExoCrutch engine: pure numerics (numpy, scipy) for the exoskeleton with robotic crutches."""
