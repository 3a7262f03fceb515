"""The paper's published numbers (Huang et al., ICRA 2022), printed next to ours. Its machine: an
i7-9700K with an RTX 2080 Ti; its cases: the 22 hard cases of [huang2021visual] (Table I) and the
10 simple cases of [xu2021efficient] (Table II). go-PGN's row is quoted by the paper itself."""

from __future__ import annotations

COLUMNS = ("actions", "time_s", "completion", "grasp_success")

TABLE_I = {  # 22 hard cases, budgets 50
    "MORE-50": (2.61, 82.0, 1.00, 0.992),
    "MCTS-50": (2.69, 208.0, 1.00, 0.991),
    "PPN": (3.68, 8.0, 1.00, 0.977),
}
TABLE_II = {  # 10 simple cases, budgets 50
    "MORE-50": (2.10, 16.0, 1.00, 1.00),
    "MCTS-50": (2.20, 32.0, 1.00, 0.934),
    "PPN": (2.70, 4.0, 1.00, 0.950),
    "go-PGN (quoted)": (2.77, None, 0.990, 0.900),
}
ABLATION_TEXT = {  # §V "Ablation Studies", 22 hard cases: actions, seconds per case
    "MORE-10": (2.8, 36.0),
    "MCTS-10": (3.19, 127.0),
    "MCTS-50": (2.69, 208.0),
}
TABLE_III = {  # 6 real cases (4 simple, 2 hard), budgets 10; time = planning only
    "MORE-10": (2.83, 36.0, 1.00, 1.00),
    "MCTS-10": (3.67, 190.0, 1.00, 0.958),
    "PPN": (3.72, 3.0, 0.945, 0.958),
    "go-PGN (quoted)": (4.62, None, 0.950, 0.866),
}
