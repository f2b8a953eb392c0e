"""Controllers (pure data, one family for planar and spatial robots), network input maps, and
the Chebyshev basis the compiled loops evaluate."""
