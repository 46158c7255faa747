"""The qualitative rebound planner of *Behind The Corner* and its numeric refinement.

Entry point: :func:`planner.rebound.plan_rebounds`. Reading order: docs/planner.md.
"""
