"""How the kernel's compiled functions are compiled (one home for the flags).

``FASTMATH`` lets LLVM fuse a multiplication and an addition into one
fused multiply-add instruction ("contract" only: no reassociation, no
assumptions about NaN or infinity). A fused operation rounds once instead
of twice, so the results are as accurate, but they differ from the unfused
ones in the last bits. It is given to two functions alone: the DOP853 step
(:func:`bellopt.sim._integrator.step`: its stage sums and the inlined
right-hand sides, about 900 multiply-adds, 48 % of a run; on this machine it made
the 38-minute reference run about 14 % faster) and the dense output's coefficients
(:func:`bellopt.sim._integrator.dense_prepare`: three more right-hand sides and the
interpolant's sums, taken at each step where a guard fires; 5 % faster again).

Why these alone: whether a multiply and an add that sit in *two* compiled
functions are fused depends on whether LLVM inlined one into the other, and that
differs between a process that compiles the kernel and one that loads it from
numba's cache. With the flag on every kernel function, a first (compiling) run and
a later (cached) run of the same cell gave different events after a few hundred
seconds. Each flagged function is a leaf: it calls no other compiled function (its
helpers are inlined by numba, with its flags) and its callers carry no flag, so no
fusion can cross its boundary: compiled and cached runs agree bit for bit
(``tests/sim/test_kernel.py::test_compiled_and_cached_kernels_agree``). Functions
declared ``inline='always'`` take the flags of the function they are inlined into.
"""

#: numba's ``fastmath`` flags of the DOP853 step and of the dense output's coefficients.
FASTMATH = {"contract"}
