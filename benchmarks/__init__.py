"""Benchmarks run by ``cornershot bench NAME``; figures are ratios against same-run baselines."""
