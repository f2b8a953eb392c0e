"""Tests of spacerobot.control: the Chebyshev basis, the input maps and the controllers."""
