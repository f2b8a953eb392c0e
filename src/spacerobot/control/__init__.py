"""Controllers (pure data, one family for planar and spatial robots), network input maps, the
Chebyshev basis the compiled loops evaluate, and the thruster allocation (compiled bounded
least squares, :mod:`spacerobot.control.allocation`)."""
