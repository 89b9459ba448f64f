"""lazymapf: fast multi-manipulator motion planning (CBLS)."""
