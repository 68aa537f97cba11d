"""Foundations: gears, step times, the parameter schema and YAML reading, errors, progress, CPU lists.

Pure Python and numpy; imports nothing else of gear_hil. The cores may import this layer.
"""
