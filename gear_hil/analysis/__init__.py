"""Recordings to named signals, ride comfort, the passive-vs-active report, the paper study (pure).
"""
