"""Infrastructure every layer may use, and which knows nothing of robots or search: ``dispatch``
(worker processes, one job each), ``fanout`` (work over local processes or Ray actors), ``atomic``
(writes that appear whole or not at all), ``stamp`` (digests of what produced a result), ``seeding``
(per-trial seeds)."""
