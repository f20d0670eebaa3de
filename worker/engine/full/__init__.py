"""Fidelity "full": flexible rotor, floating rings and housing on four 2D JFO films."""
