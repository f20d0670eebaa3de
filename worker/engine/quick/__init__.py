"""Fidelity "quick": rigid rotor on two floating ring bearings with short-bearing films."""
