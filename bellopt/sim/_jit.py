"""How the kernel's compiled functions are compiled (one home for the flags).

``FASTMATH`` lets LLVM fuse a multiplication and an addition into one
fused multiply-add instruction ("contract" only: no reassociation, no
assumptions about NaN or infinity). A fused operation rounds once instead
of twice, so the results are as accurate or more, but they differ from the
unfused ones in the last bits; on this machine it made the 38-minute
reference run 14 % faster (a DOP853 step is ~900 multiply-adds).
Functions declared ``inline='always'`` take the flags of the function they
are inlined into.
"""

#: numba's ``fastmath`` flags of the kernel's functions.
FASTMATH = {"contract"}
