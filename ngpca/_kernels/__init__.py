"""The compiled (numba) kernels of ngpca and the numpy reference they are tested against.

* :mod:`~ngpca._kernels.reference`: the online training step of the paper (eq. 1-7, RRLSA,
  Fig. 1) in plain numpy, one pattern at a time: the definition the compiled loops follow;
* :mod:`~ngpca._kernels.generic`: that training compiled for every ``d`` and ``q``, with the
  exact cut-off of units whose update cannot change a double;
* :mod:`~ngpca._kernels.fused`: the generic loop fused and unrolled for the shapes of
  :data:`~ngpca._kernels.fused.codegen.GENERATED` (``codegen`` writes ``_generated/``, the
  ``driver`` runs it; any other shape runs the generic loop, logged once per shape);
* :mod:`~ngpca._kernels.recall`: the compiled recall (eq. 8-11, 15);
  :mod:`~ngpca._kernels.rollout`: one reproduction step with its memory test and the closed
  loop of Fig. 2; :mod:`~ngpca._kernels.batch`: the batch ranking step.

Everything compiles lazily on first use (importing ngpca compiles nothing) and is cached on
disk beside its source.

The contract between the three training loops
---------------------------------------------
* **Generic against reference: the same arithmetic, to rounding.** The generic loop runs the
  reference's steps with each unit's sums in the same order, but numba may contract and
  vectorise them, so the two agree within ``rtol = 1e-9`` on all four state arrays after
  every chunk of steps (``tests/ngpca/test_kernel.py``, random shapes, both rankings, with
  and without the cut-off). The cut-off itself leaves the untruncated step's centres and
  residual variances bit for bit and moves an eigenvalue by at most a few ulps
  (``tests/ngpca/test_cutoff.py``).
* **Fused against generic: bit for bit.** The generated code loads each unit's entries once,
  sums over ``i`` (or ``l``) in the generic loop's order and stores once, operation for
  operation the generic arithmetic, and the driver ranks as the generic loop does; the state
  and the returned error are identical (``assert_array_equal``) over full schedules, random
  runs (hypothesis), every update path (all units, gathered blocks, one by one) and a unit
  that loses a direction (``tests/ngpca/test_fused.py``, every shape of the registry). The
  same test checks that each committed ``_generated`` file is what ``codegen`` writes now.
* **Recall:** the compiled completion against
  :meth:`ngpca.recall.ConstrainedRecall.complete_reference` (``tests/ngpca/test_kernel.py``)
  and the compiled rollout loop against the step-by-step loop of
  :class:`~ngpca.sequence.Reproducer`, bit for bit (``tests/ngpca/test_fused_recall.py``).

Hence a trained model does not depend on whether a shape is generated: adding a shape to the
registry (and running ``python -m ngpca._kernels.fused.codegen``) changes only the speed.
"""
