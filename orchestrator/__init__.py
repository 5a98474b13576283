"""wavecat.orchestrator: the co-simulation master (fmpy), the GA driver and the command line.

This package knows FMI and files; it holds no physics: every equation lives in `wavecat`.
"""
