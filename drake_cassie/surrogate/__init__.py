"""Identified models as walkers: SurrogateWalker (LinearSystem + planar kinematics)."""
