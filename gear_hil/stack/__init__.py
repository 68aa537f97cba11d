"""Running the stack: processes, the Fast DDS environment, run orchestration, faults, conformance (pure).
"""
