"""The paper's experiments (Table 2, Fig. 7, Fig. 9) as sweeps with their tables, plots and
CSV files, and their progress in a terminal; no viser."""
