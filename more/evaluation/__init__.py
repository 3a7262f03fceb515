"""Running the system and measuring it: one trial (``episode``), trials over case suites with
resumable logs and CSVs (``trials``), metrics (``metrics``) and evaluation runs on disk
(``results``), search trees collected as PPN data (``collect``), the held-out grasp-evaluator
comparison (``gpn_eval``), the lifelong loop (``lifelong``) and the benchmarks (``bench``)."""
