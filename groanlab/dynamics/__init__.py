"""Nonlinear dynamics of models: stability, sections, bifurcation, Lyapunov, studies.

See docs/architecture.md "Dynamics (layer 4)".
"""
