"""NGPCA Studio: the arm, the experiments, the browser studio and the command line, built on
the :mod:`ngpca` library (imports run one way: see the Architecture page)."""
