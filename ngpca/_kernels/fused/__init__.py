"""The generic online loop fused and unrolled for a few shapes: :mod:`.codegen` writes the
kernels of every shape of :data:`.codegen.GENERATED` into ``_generated/``, :mod:`.driver`
runs them (see :mod:`ngpca._kernels` for the bit-for-bit contract)."""
