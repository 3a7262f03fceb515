"""``python -m more.bench`` (docs/DESIGN.md §4 contract): the benchmarks of ``more.evaluation.bench``."""

from more.evaluation.bench import main

if __name__ == "__main__":
    raise SystemExit(main())
