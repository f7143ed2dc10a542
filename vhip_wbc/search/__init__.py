"""Maximum recoverable push search (thesis 5-2-1, Fig. 5-1).

For every (push direction, controller) pair a deterministic bisection on the normalized
impulse ``i = ∫F dt / m`` (m/s, eq. 5-7) finds the largest push the robot recovers from.

Modules, one concept each:

- :mod:`~vhip_wbc.search.directions` — parse ``--directions`` / ``--controllers``;
- :mod:`~vhip_wbc.search.bisection` — the per-pair bracket/bisection state machine;
- :mod:`~vhip_wbc.search.spec` — the frozen description of a search (what resumes compare);
- :mod:`~vhip_wbc.search.store` — the append-only, fsync'd JSON-lines trial record;
- :mod:`~vhip_wbc.search.executors` — serial, local process pool and Ray executors;
- :mod:`~vhip_wbc.search.runner` — the scheduler tying them together;
- :mod:`~vhip_wbc.search.results` — results/gains tables, CSV, JSON, Markdown;
- the Fig. 5-1 style polar plot is :mod:`vhip_wbc.recording.polar`;
- :mod:`~vhip_wbc.search.baseline` — CI regression baselines.
"""
