"""The tasks a user runs: the design study, the design search, machining programs."""
