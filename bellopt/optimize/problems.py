"""The launch problems of the benchmark (one place; the problem files call the same entry).

Each entry: ``name``, ``lr`` (m), ``torque`` (N m), ``target`` (scheme),
``amax`` (N m, None = :func:`~bellopt.optimize.launch.default_amax`), ``note``.
The cells are taken from the settled scheme diagram (constant ``T`` from rest).
"""
LAUNCH_BENCHMARK = [
    dict(name="falling_2_reference", lr=0.0, torque=229.6, target="falling_2", amax=None,
         note="the reference bell (The Heart of Lodz)"),
    dict(name="flying_2_low_lr", lr=-1.0, torque=600.0, target="flying_2", amax=None,
         note="flying clapper at low l_r and high T"),
    dict(name="double_kiss", lr=0.15, torque=275.0, target="double_kiss", amax=None,
         note="double kiss band, l_r 0.10-0.16 m"),
    dict(name="falling_1", lr=-0.05, torque=200.0, target="falling_1", amax=None,
         note="asymmetric falling clapper (two mirror-image orbits)"),
]

__all__ = ["LAUNCH_BENCHMARK", "problem"]


def problem(name: str) -> dict:
    """The benchmark problem called ``name``."""
    for p in LAUNCH_BENCHMARK:
        if p["name"] == name:
            return dict(p)
    raise KeyError(f"no launch problem {name!r}; known: {[p['name'] for p in LAUNCH_BENCHMARK]}")
