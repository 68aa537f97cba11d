"""The offline simulator and what checks it: theory, closed-loop stability, statistics, tuning (pure).
"""
