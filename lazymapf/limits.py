"""The bounds every input is held to, so that each run ends in bounded time and memory.

A scene file, a command-line option or a roadmap file outside these bounds is
rejected with one clear error naming the field, before anything is built. The
numbers are documented, with the reason for each, in the scene-file reference
(``docs/scene_file.rst``, "Limits"); change them there too.
"""

from __future__ import annotations

# Files.
MAX_SCENE_BYTES = 4 * 1024 * 1024
"""A scene file larger than this is refused before it is parsed (4 MiB: a
thousand obstacles with long trajectories take well under 1 MiB)."""
MAX_TOML_DEPTH = 32
"""Deepest nesting of arrays and tables in a scene (a scene needs 4: a
trajectory inside an obstacle inside the array of obstacles)."""
MAX_MESH_BYTES = 64 * 1024 * 1024
"""An obstacle mesh file larger than this is refused before Coal reads it."""

# The world.
MAX_ARMS = 12
"""Arms in one scene: the project plans 1-10 arms; 12 leaves headroom. Memory
grows with the arm pairs (one pair checker each): measured peak 0.68 GB for 10
Pandas, 0.86 GB for 12, 1.9 GB for 20."""
MAX_OBSTACLES = 1000
"""Obstacles in one scene; every arm link is checked against each of them."""
MAX_ARM_OBSTACLES = 4000
"""Arms times obstacles: each arm's checker holds every (link, obstacle) pair,
about 0.3 MB per arm and obstacle (measured: 1 Panda with 1000 spheres 0.65 GB
peak, 3 Pandas with 1000 spheres 1.2 GB)."""
MAX_TRAJECTORY_SAMPLES = 10000
"""Samples of one moving obstacle's trajectory."""
MAX_COORDINATE = 100.0
"""Largest absolute x, y or z of a base or an obstacle position, in metres (a work
cell is a few metres across; Coal's bounding volumes break near 1e15)."""
MIN_SIZE, MAX_SIZE = 1e-6, 100.0
"""Obstacle dimensions (box sides, radii, lengths, mesh scales), in metres."""
MAX_ANGLE = 100.0
"""Largest absolute roll, pitch or yaw in radians (beyond it sin/cos lose precision
for no purpose: any orientation is reachable within [-pi, pi])."""
MAX_TIME = 1e6
"""Largest trajectory time, time limit or step time, in seconds."""

# Motion checking.
MIN_RESOLUTION, MAX_RESOLUTION = 0.005, 0.2
"""Swept-interpolation step in radians (max-norm), 1/10 to 4 times the default 0.05.
Below it one motion check of a long composite motion (RRT-Connect) takes longer
than the 0.1 s a time limit may be overshot; above it a link 1 m long moves 20 cm
between samples, and a sampled check no longer means "collision free"."""
MAX_SCREEN_FACTOR = 100.0
"""Largest step of deferred certification's sampled screen, in multiples of the
resolution (the screen stays sound at any step: certification decides)."""

# Roadmaps.
MAX_VERTICES = 100_000
"""Roadmap vertices per robot (2.5 times the paper's largest, 40 000)."""
MAX_EDGES = 20_000_000
"""Expected candidate edges of one roadmap (about 0.5 GB of arrays), estimated
from ``n`` and the connection radius before anything is allocated."""
MAX_L1_LENGTH = 1000.0
"""Largest ``m_dist`` and connection ``radius`` (L1, radians): more than the
L1 diameter of any arm's joint box (seven joints of 4 pi span 88 rad)."""
MAX_ROADMAP_BYTES = 1024**3
"""Uncompressed size of a roadmap file's arrays (what MAX_VERTICES vertices and
MAX_EDGES edges need, about 0.5 GB, with room to spare)."""
MAX_SAMPLING_COUNT = 1_000_000
"""Largest ``max_count`` (consecutive rejected samples that end sampling)."""

# Planning.
MAX_EPS = 1e6
"""Largest heuristic inflation (and focal bound); beyond it the search is greedy anyway."""
MAX_COST_WEIGHT = 1e6
"""Largest ``wait_cost``."""
MAX_CT_NODES = 10**9
"""Largest ``max_ct_nodes``."""
MAX_SEED = 2**32 - 1
"""Seeds are integers in [0, MAX_SEED] (what numpy and OMPL both accept)."""
