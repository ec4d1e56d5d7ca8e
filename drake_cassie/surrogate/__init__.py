"""Identified models as walkers: SurrogateWalker (AffineSystem + planar kinematics)."""
